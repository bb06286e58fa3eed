#pragma once
/// @file Stage.h
/// @brief The main() of every simulcap-<stage> executable: parse, configure, run, report.
///
///   int main(int argc, char** argv) {
///     CommandSpec spec{...};
///     return runStage(argc, argv, spec, [](StageContext& ctx) { ...; });
///   }
///
/// InputError and UsageError end with "simulcap-<stage>: error: <file>: <problem>" and exit
/// code 2; other exceptions with exit code 1. A partial output folder that this run created
/// is removed on bad input, so nothing is left behind; one from an earlier run is kept for
/// resuming.

#include <functional>
#include <memory>
#include <optional>

#include "config/Config.h"
#include "stage/CommandLine.h"
#include "stage/StageOutput.h"

namespace simulcap {

class StageContext {
 public:
  const CommandSpec& spec() const { return spec_; }
  const Arguments& args() const { return args_; }
  const Config& config() const { return config_; }
  int seed() const { return seed_; }
  /// @brief Worker threads in effect (the TBB limit is set for the whole run).
  int threads() const { return threads_; }

  /// @brief Checks --output against the inputs and opens (or resumes) DIR.partial/.
  /// Call it after the inputs are validated. @p inputs maps names to input paths.
  StageOutput& openOutput(const std::vector<std::pair<std::string, fs::path>>& inputs);
  StageOutput* output() { return output_.get(); }

  /// @brief Times a named step into stage.json (a no-op timer before openOutput()).
  ScopedStep step(const std::string& name) { return ScopedStep(output_.get(), name); }

 private:
  friend int runStage(int, char**, const CommandSpec&, const std::function<void(StageContext&)>&);
  StageContext(CommandSpec spec, Arguments args, Config config, int seed, int threads)
      : spec_(std::move(spec)),
        args_(std::move(args)),
        config_(std::move(config)),
        seed_(seed),
        threads_(threads) {}
  CommandSpec spec_;
  Arguments args_;
  Config config_;
  int seed_;
  int threads_;
  std::unique_ptr<StageOutput> output_;
};

/// @brief Runs a stage: returns the process exit code (0, 1 or 2).
int runStage(int argc, char** argv, const CommandSpec& spec,
             const std::function<void(StageContext&)>& body);

/// @brief One subcommand of a multi-command executable (simulcap-body export, ...): its
/// spec's name is the subcommand's, e.g. "export".
struct StageCommand {
  CommandSpec spec;
  std::function<void(StageContext&)> body;
};

/// @brief main() of an executable with subcommands: "simulcap-<tool> <command> [options]".
/// --help alone lists the commands; "<command> --help" shows that command's options.
/// Each command runs exactly as runStage() with the spec named "<tool> <command>".
int runStageCommands(int argc, char** argv, const std::string& tool, const std::string& summary,
                     std::vector<StageCommand> commands);

/// @brief The project version written into every manifest.
const char* simulcapVersion();

}  // namespace simulcap
