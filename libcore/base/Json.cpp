#include "base/Json.h"

#include <cmath>
#include <limits>

#include "base/Error.h"
#include "base/Files.h"

namespace simulcap {

namespace {

/// @brief 1-based line and column of byte offset @p pos in @p text.
std::pair<int, int> lineColumn(const std::string& text, std::size_t pos) {
  int line = 1, col = 1;
  for (std::size_t i = 0; i < pos && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return {line, col};
}

}  // namespace

OrderedJson readJsonFile(const std::filesystem::path& path) {
  const std::string text = readTextFile(path);
  try {
    return OrderedJson::parse(text, nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::parse_error& e) {
    const auto [line, col] = lineColumn(text, e.byte > 0 ? e.byte - 1 : 0);
    throw InputError(
        path, "invalid JSON at line " + std::to_string(line) + ", column " + std::to_string(col));
  }
}

void writeJsonAtomic(const std::filesystem::path& path, const OrderedJson& json) {
  writeTextAtomic(path, json.dump(2) + "\n");
}

int jsonFirstFrame(const OrderedJson& obj, const std::filesystem::path& file) {
  if (!obj.is_object() || !obj.contains("first_frame")) return 0;
  const OrderedJson& v = obj.at("first_frame");
  if (!v.is_number_integer() || v.get<long long>() < 0 ||
      v.get<long long>() > std::numeric_limits<int>::max()) {
    throw InputError(file, "\"first_frame\" must be an integer >= 0, got " + v.dump());
  }
  return static_cast<int>(v.get<long long>());
}

const char* jsonTypeName(const OrderedJson& value) {
  if (value.is_boolean()) return "boolean";
  if (value.is_number()) return "number";
  if (value.is_string()) return "string";
  if (value.is_array()) return "array";
  if (value.is_object()) return "object";
  return "null";
}

template <class T>
T jsonField(const OrderedJson& obj, const char* key, const std::filesystem::path& file) {
  if (!obj.is_object() || !obj.contains(key)) {
    throw InputError(file, std::string("missing field \"") + key + "\"");
  }
  const OrderedJson& v = obj.at(key);
  try {
    if constexpr (std::is_floating_point_v<T>) {
      if (!v.is_number()) throw std::invalid_argument("not a number");
      const T x = v.get<T>();
      if (!std::isfinite(x)) throw std::invalid_argument("not finite");
      return x;
    } else if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
      if (!v.is_number_integer()) throw std::invalid_argument("not an integer");
      return v.get<T>();
    } else {
      return v.get<T>();
    }
  } catch (const std::exception&) {
    throw InputError(
        file, std::string("field \"") + key + "\" has the wrong type (" + jsonTypeName(v) + ")");
  }
}

template double jsonField<double>(const OrderedJson&, const char*, const std::filesystem::path&);
template float jsonField<float>(const OrderedJson&, const char*, const std::filesystem::path&);
template int jsonField<int>(const OrderedJson&, const char*, const std::filesystem::path&);
template bool jsonField<bool>(const OrderedJson&, const char*, const std::filesystem::path&);
template std::string jsonField<std::string>(const OrderedJson&, const char*,
                                            const std::filesystem::path&);
template std::vector<double> jsonField<std::vector<double>>(const OrderedJson&, const char*,
                                                            const std::filesystem::path&);
template std::vector<int> jsonField<std::vector<int>>(const OrderedJson&, const char*,
                                                      const std::filesystem::path&);

}  // namespace simulcap
