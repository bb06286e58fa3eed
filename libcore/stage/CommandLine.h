#pragma once
/// @file CommandLine.h
/// @brief Declarative command lines for simulcap-<stage> executables with generated --help.

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace simulcap {

/// @brief What an executable accepts. Common options (--config, --set, --threads, --seed,
/// --verbose, --quiet, --print-config, --help; --output for stages that write a folder)
/// are added by the framework.
struct CommandSpec {
  struct Option {
    std::string name;  ///< without the leading "--"
    std::string meta;  ///< value placeholder, empty for flags
    std::string help;
    std::string defaultValue;
    bool repeated = false;
    bool required = false;
  };
  struct Positional {
    std::string meta;
    std::string help;
  };

  std::string name;         ///< stage name: executable is simulcap-<name>
  std::string summary;      ///< one line
  std::string description;  ///< paragraphs shown by --help
  std::vector<Positional> positionals;
  std::vector<Option> options;
  bool writesOutput = true;                 ///< adds the required --output DIR
  std::vector<std::string> configSections;  ///< parts of the config this stage uses
  /// Non-empty: the stage takes --preset NAME, the overlay configs/<presetFolder>/NAME.jsonc
  /// applied over the defaults before any --config or --set (default: presetDefault).
  std::string presetFolder;
  std::string presetDefault = "default";

  CommandSpec& positional(std::string meta, std::string help);
  CommandSpec& option(std::string name, std::string meta, std::string help,
                      std::string defaultValue = "");
  CommandSpec& requiredOption(std::string name, std::string meta, std::string help);
  CommandSpec& repeatedOption(std::string name, std::string meta, std::string help);
  CommandSpec& flag(std::string name, std::string help);
};

/// @brief Parsed command line. Values are strings; typed getters throw UsageError.
class Arguments {
 public:
  const std::string& positional(std::size_t i) const { return positionals_.at(i); }
  std::size_t positionalCount() const { return positionals_.size(); }
  /// @brief Value of an option (its default when not given).
  const std::string& value(const std::string& name) const;
  const std::vector<std::string>& values(const std::string& name) const;
  bool given(const std::string& name) const;
  bool flag(const std::string& name) const { return given(name); }
  int intValue(const std::string& name) const;
  double doubleValue(const std::string& name) const;
  /// @brief The options as given (for manifests), without the purely cosmetic ones.
  std::map<std::string, std::vector<std::string>> recorded() const;

 private:
  friend Arguments parseCommandLine(const CommandSpec&, int, const char* const*);
  std::vector<std::string> positionals_;
  std::map<std::string, std::vector<std::string>> values_;
  std::map<std::string, std::string> defaults_;
  std::map<std::string, bool> isFlag_;
};

/// @brief The spec with the common options appended.
CommandSpec withCommonOptions(CommandSpec spec);

/// @brief Parses argv against @p spec (which must already have the common options).
/// Throws UsageError on an unknown option, a missing value or a wrong positional count.
Arguments parseCommandLine(const CommandSpec& spec, int argc, const char* const* argv);

/// @brief The text that --help prints.
std::string helpText(const CommandSpec& spec);

}  // namespace simulcap
