#include "stage/CommandLine.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "base/Error.h"

namespace simulcap {

CommandSpec& CommandSpec::positional(std::string meta, std::string help) {
  positionals.push_back({std::move(meta), std::move(help)});
  return *this;
}
CommandSpec& CommandSpec::option(std::string n, std::string meta, std::string help,
                                 std::string def) {
  options.push_back({std::move(n), std::move(meta), std::move(help), std::move(def), false, false});
  return *this;
}
CommandSpec& CommandSpec::requiredOption(std::string n, std::string meta, std::string help) {
  options.push_back({std::move(n), std::move(meta), std::move(help), "", false, true});
  return *this;
}
CommandSpec& CommandSpec::repeatedOption(std::string n, std::string meta, std::string help) {
  options.push_back({std::move(n), std::move(meta), std::move(help), "", true, false});
  return *this;
}
CommandSpec& CommandSpec::flag(std::string n, std::string help) {
  options.push_back({std::move(n), "", std::move(help), "", false, false});
  return *this;
}

namespace {

const char* const kCommonNames[] = {"output",  "config", "set",  "threads",     "seed",
                                    "verbose", "quiet",  "help", "print-config"};

bool isCommon(const std::string& name) {
  return std::find(std::begin(kCommonNames), std::end(kCommonNames), name) !=
         std::end(kCommonNames);
}

const CommandSpec::Option* findOption(const CommandSpec& spec, const std::string& name) {
  for (const auto& o : spec.options) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

}  // namespace

CommandSpec withCommonOptions(CommandSpec spec) {
  if (spec.writesOutput) {
    spec.requiredOption("output", "DIR",
                        "the stage's output folder; written as DIR.partial/ and renamed to DIR "
                        "when complete (a previous artifact there is replaced)");
  }
  if (!spec.presetFolder.empty()) {
    spec.option("preset", "NAME",
                "preset: the config overlay configs/" + spec.presetFolder +
                    "/NAME.jsonc, applied before --config and --set",
                spec.presetDefault);
  }
  spec.repeatedOption("config", "FILE",
                      "config overlay (JSON with comments); applied in order over the defaults");
  spec.repeatedOption("set", "KEY=VALUE", "override one config value, e.g. --set cloth.dt=0.0005");
  spec.option("threads", "N", "worker threads (0 = all cores)", "0");
  spec.option("seed", "N", "random seed", "0");
  spec.flag("verbose", "more messages");
  spec.flag("quiet", "no progress messages");
  spec.flag("print-config", "print the resolved config and exit");
  spec.flag("help", "show this help and exit");
  return spec;
}

const std::string& Arguments::value(const std::string& name) const {
  auto it = values_.find(name);
  if (it != values_.end() && !it->second.empty()) return it->second.back();
  auto d = defaults_.find(name);
  if (d == defaults_.end()) throw UsageError("internal: no option --" + name);
  return d->second;
}

const std::vector<std::string>& Arguments::values(const std::string& name) const {
  static const std::vector<std::string> kEmpty;
  auto it = values_.find(name);
  return it == values_.end() ? kEmpty : it->second;
}

bool Arguments::given(const std::string& name) const { return values_.count(name) > 0; }

int Arguments::intValue(const std::string& name) const {
  const std::string& v = value(name);
  try {
    std::size_t used = 0;
    const int x = std::stoi(v, &used);
    if (used != v.size()) throw std::invalid_argument(v);
    return x;
  } catch (const std::exception&) {
    throw UsageError("--" + name + " expects an integer, got \"" + v + "\"");
  }
}

double Arguments::doubleValue(const std::string& name) const {
  const std::string& v = value(name);
  try {
    std::size_t used = 0;
    const double x = std::stod(v, &used);
    if (used != v.size() || !std::isfinite(x)) throw std::invalid_argument(v);
    return x;
  } catch (const std::exception&) {
    throw UsageError("--" + name + " expects a finite number, got \"" + v + "\"");
  }
}

std::map<std::string, std::vector<std::string>> Arguments::recorded() const {
  std::map<std::string, std::vector<std::string>> out;
  for (const auto& [k, v] : values_) {
    if (k == "verbose" || k == "quiet" || k == "threads" || k == "output" || k == "help") continue;
    out[k] = v;
  }
  return out;
}

Arguments parseCommandLine(const CommandSpec& spec, int argc, const char* const* argv) {
  Arguments args;
  for (const auto& o : spec.options) {
    args.defaults_[o.name] = o.defaultValue;
    args.isFlag_[o.name] = o.meta.empty();
  }
  bool onlyPositionals = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (onlyPositionals || a.size() < 3 || a.compare(0, 2, "--") != 0) {
      if (a == "--") {
        onlyPositionals = true;
        continue;
      }
      if (!onlyPositionals && a.size() > 1 && a[0] == '-' && a != "-") {
        throw UsageError("unknown option " + a + " (see --help)");
      }
      args.positionals_.push_back(a);
      continue;
    }
    std::string name = a.substr(2), inlineValue;
    bool hasInline = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      inlineValue = name.substr(eq + 1);
      name = name.substr(0, eq);
      hasInline = true;
    }
    const CommandSpec::Option* opt = findOption(spec, name);
    if (!opt) throw UsageError("unknown option --" + name + " (see --help)");
    if (name == "help") {
      args.values_["help"].push_back("");
      return args;  // nothing else is checked when help is asked for
    }
    auto& slot = args.values_[name];
    if (opt->meta.empty()) {
      if (hasInline) throw UsageError("option --" + name + " takes no value");
      slot.push_back("1");
      continue;
    }
    if (!opt->repeated && !slot.empty()) throw UsageError("option --" + name + " given twice");
    if (hasInline) {
      slot.push_back(inlineValue);
    } else {
      if (i + 1 >= argc) throw UsageError("option --" + name + " needs a value " + opt->meta);
      slot.push_back(argv[++i]);
    }
  }
  if (args.given("print-config")) return args;
  for (const auto& o : spec.options) {
    if (o.required && !args.given(o.name)) {
      throw UsageError("missing required option --" + o.name + " " + o.meta + " (see --help)");
    }
  }
  if (args.positionals_.size() != spec.positionals.size()) {
    std::string expected;
    for (const auto& p : spec.positionals) expected += " " + p.meta;
    throw UsageError("expected " + std::to_string(spec.positionals.size()) + " argument(s)" +
                     (expected.empty() ? "" : " (" + expected.substr(1) + ")") + ", got " +
                     std::to_string(args.positionals_.size()) + " (see --help)");
  }
  return args;
}

std::string helpText(const CommandSpec& spec) {
  std::ostringstream os;
  os << "simulcap-" << spec.name << ": " << spec.summary << "\n\nusage: simulcap-" << spec.name
     << " [options]";
  for (const auto& o : spec.options) {
    if (o.required) os << " --" << o.name << " " << o.meta;
  }
  for (const auto& p : spec.positionals) os << " " << p.meta;
  os << "\n";
  if (!spec.description.empty()) os << "\n" << spec.description << "\n";
  auto line = [&](const std::string& left, const std::string& help) {
    os << "  " << left;
    if (left.size() < 24) {
      os << std::string(24 - left.size(), ' ');
    } else {
      os << "\n" << std::string(26, ' ');
    }
    os << help << "\n";
  };
  if (!spec.positionals.empty()) {
    os << "\narguments:\n";
    for (const auto& p : spec.positionals) line(p.meta, p.help);
  }
  auto block = [&](bool common) {
    for (const auto& o : spec.options) {
      if (isCommon(o.name) != common) continue;
      std::string help = o.help;
      if (!o.defaultValue.empty()) help += " [default: " + o.defaultValue + "]";
      if (o.repeated) help += " (repeatable)";
      line("--" + o.name + (o.meta.empty() ? "" : " " + o.meta), help);
    }
  };
  bool anyOwn = std::any_of(spec.options.begin(), spec.options.end(),
                            [](const auto& o) { return !isCommon(o.name); });
  if (anyOwn) {
    os << "\noptions:\n";
    block(false);
  }
  os << "\ncommon options:\n";
  block(true);
  os << "\nexit codes: 0 success, 2 bad usage or bad input (message names the file), "
        "1 other failure\n";
  return os.str();
}

}  // namespace simulcap
