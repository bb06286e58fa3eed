#pragma once
/// @file Config.h
/// @brief Layered parameters: the project's defaults file, then user files, then --set.
///
/// The defaults (configs/default.jsonc) define every key and its type. A user overlay may
/// only change existing keys, with a value of the same JSON type; anything else is an
/// error naming the key and the file. Keys are addressed by dotted paths ("cloth.dt").

#include <filesystem>
#include <string>
#include <vector>

#include "base/Json.h"

namespace simulcap {

class Config {
 public:
  Config() = default;

  /// @brief Loads the defaults file that defines the schema (all keys and their types).
  static Config loadDefaults(const std::filesystem::path& file);

  /// @brief Folder of the project's config files: $SIMULCAP_CONFIG_DIR, else the source
  /// tree's configs/ (compiled in), else <exe>/../share/simulcap/configs.
  static std::filesystem::path defaultDirectory();

  /// @brief Applies a user file; its keys must exist in the defaults with the same type.
  void overlayFile(const std::filesystem::path& file);

  /// @brief Applies "dotted.key=value"; value is parsed as JSON, else taken as a string.
  void set(const std::string& assignment);

  /// @brief Value at a dotted path; throws UsageError if it is missing or of another type.
  template <class T>
  T get(const std::string& dotted) const;

  bool has(const std::string& dotted) const;

  /// @brief The resolved tree (or only the listed top-level sections).
  const OrderedJson& tree() const { return tree_; }
  OrderedJson sections(const std::vector<std::string>& names) const;

  /// @brief Files that were applied, in order (defaults first).
  const std::vector<std::string>& sources() const { return sources_; }

 private:
  void merge(const OrderedJson& overlay, OrderedJson& base, const std::string& prefix,
             const std::string& origin);

  OrderedJson tree_ = OrderedJson::object();
  std::vector<std::string> sources_;
};

}  // namespace simulcap
