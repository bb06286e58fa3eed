#include "config/Config.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>

#include "base/Error.h"

#ifndef SIMULCAP_DEFAULT_CONFIG_DIR
#define SIMULCAP_DEFAULT_CONFIG_DIR ""
#endif

namespace simulcap {

namespace {

/// @brief Same JSON kind for overlay checks (all numbers are one kind; an integer default
/// accepts only integers).
bool sameKind(const OrderedJson& a, const OrderedJson& b) {
  if (a.is_number() && b.is_number()) {
    return !(a.is_number_integer() && !b.is_number_integer());
  }
  return a.type() == b.type();
}

std::vector<std::string> splitDotted(const std::string& dotted) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted.find('.', start);
    parts.push_back(dotted.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return parts;
}

const OrderedJson* find(const OrderedJson& root, const std::string& dotted) {
  const OrderedJson* node = &root;
  for (const auto& part : splitDotted(dotted)) {
    if (!node->is_object() || !node->contains(part)) return nullptr;
    node = &node->at(part);
  }
  return node;
}

void rejectNonFinite(const OrderedJson& v, const std::string& key, const std::string& origin) {
  if (v.is_number_float() && !std::isfinite(v.get<double>())) {
    throw InputError(origin, "key \"" + key + "\" is not a finite number");
  }
  if (v.is_array() || v.is_object()) {
    for (const auto& item : v) rejectNonFinite(item, key, origin);
  }
}

}  // namespace

Config Config::loadDefaults(const std::filesystem::path& file) {
  Config c;
  c.tree_ = readJsonFile(file);
  if (!c.tree_.is_object()) throw InputError(file, "a config file must hold a JSON object");
  c.sources_.push_back(file.string());
  return c;
}

std::filesystem::path Config::defaultDirectory() {
  if (const char* env = std::getenv("SIMULCAP_CONFIG_DIR"); env && *env) return env;
  const std::filesystem::path compiled = SIMULCAP_DEFAULT_CONFIG_DIR;
  if (!compiled.empty() && std::filesystem::is_directory(compiled)) return compiled;
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return exe.parent_path().parent_path() / "share" / "simulcap" / "configs";
}

void Config::merge(const OrderedJson& overlay, OrderedJson& base, const std::string& prefix,
                   const std::string& origin) {
  for (auto it = overlay.begin(); it != overlay.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (!base.contains(it.key())) throw InputError(origin, "unknown config key \"" + key + "\"");
    OrderedJson& target = base[it.key()];
    if (target.is_object()) {
      if (!it.value().is_object()) {
        throw InputError(origin, "config key \"" + key + "\" is a section, not a value");
      }
      merge(it.value(), target, key, origin);
      continue;
    }
    if (!sameKind(target, it.value())) {
      throw InputError(origin, "config key \"" + key + "\" must be a " + jsonTypeName(target) +
                                   " (got " + jsonTypeName(it.value()) + ")");
    }
    rejectNonFinite(it.value(), key, origin);
    target = it.value();
  }
}

void Config::overlayFile(const std::filesystem::path& file) {
  const OrderedJson overlay = readJsonFile(file);
  if (!overlay.is_object()) throw InputError(file, "a config file must hold a JSON object");
  merge(overlay, tree_, "", file.string());
  sources_.push_back(file.string());
}

void Config::set(const std::string& assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw UsageError("--set expects key=value, got \"" + assignment + "\"");
  }
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  OrderedJson value;
  try {
    value = OrderedJson::parse(text);
  } catch (const nlohmann::json::parse_error&) {
    value = text;  // a bare word is a string
  }
  OrderedJson overlay = value;
  const auto parts = splitDotted(key);
  for (auto it = parts.rbegin(); it != parts.rend(); ++it) {
    OrderedJson wrapped = OrderedJson::object();
    wrapped[*it] = std::move(overlay);
    overlay = std::move(wrapped);
  }
  merge(overlay, tree_, "", "--set " + key);
  sources_.push_back("--set " + assignment);
}

bool Config::has(const std::string& dotted) const { return find(tree_, dotted) != nullptr; }

template <class T>
T Config::get(const std::string& dotted) const {
  const OrderedJson* v = find(tree_, dotted);
  if (!v) throw UsageError("config has no key \"" + dotted + "\"");
  try {
    return v->get<T>();
  } catch (const nlohmann::json::exception&) {
    throw UsageError("config key \"" + dotted + "\" has type " + jsonTypeName(*v));
  }
}

OrderedJson Config::sections(const std::vector<std::string>& names) const {
  OrderedJson out = OrderedJson::object();
  for (const auto& n : names) {
    if (!tree_.contains(n)) throw UsageError("config has no section \"" + n + "\"");
    out[n] = tree_.at(n);
  }
  return out;
}

template double Config::get<double>(const std::string&) const;
template float Config::get<float>(const std::string&) const;
template int Config::get<int>(const std::string&) const;
template bool Config::get<bool>(const std::string&) const;
template std::string Config::get<std::string>(const std::string&) const;
template std::vector<double> Config::get<std::vector<double>>(const std::string&) const;
template OrderedJson Config::get<OrderedJson>(const std::string&) const;

}  // namespace simulcap
