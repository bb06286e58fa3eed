#pragma once
/// @file StageOutput.h
/// @brief A stage's output folder: written as DIR.partial/, one atomic file at a time,
/// resumable, and renamed to DIR with a stage.json manifest when complete.

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "base/FileSink.h"
#include "base/Json.h"

namespace simulcap {

namespace fs = std::filesystem;

class StageOutput {
 public:
  /// @brief What identifies a run for resuming: a partial folder is reused only when its
  /// recorded identity equals this one.
  struct Identity {
    std::string stage;
    std::string version;
    OrderedJson inputs;   ///< named input paths
    OrderedJson options;  ///< recorded command-line options
    OrderedJson config;   ///< resolved config sections
    int seed = 0;
  };

  /// @brief Checks @p finalDir (not a file, not overlapping an input, not a foreign
  /// folder) and opens or resumes DIR.partial/.
  StageOutput(fs::path finalDir, Identity identity, const std::vector<fs::path>& inputPaths);

  /// @brief Throws InputError if @p finalDir cannot be a stage output for these inputs.
  static void checkTarget(const fs::path& finalDir, const std::vector<fs::path>& inputPaths);

  const fs::path& finalDir() const { return final_; }
  const fs::path& partialDir() const { return partial_; }
  bool resumed() const { return resumed_; }
  /// @brief True if this run created the partial folder (so a failure may remove it).
  bool createdNow() const { return createdNow_; }

  /// @brief Absolute path of @p rel inside the partial folder (parent folders created).
  fs::path path(const std::string& rel) const;
  /// @brief True if @p rel was completely written (by this run or a resumed one).
  bool has(const std::string& rel) const;
  /// @brief Atomically writes @p rel with @p writer (given the temporary path).
  void write(const std::string& rel, const std::function<void(const fs::path&)>& writer);
  void writeText(const std::string& rel, const std::string& text);
  void writeJson(const std::string& rel, const OrderedJson& json);

  /// @brief This output as a FileSink (writes go through write(), has() through has()).
  FileSink sink();

  /// @brief Folder for per-frame state checkpoints; removed by commit().
  fs::path checkpointDir() const;

  /// @brief Adds wall time to a named step of the manifest.
  void addStepTime(const std::string& step, double seconds);

  /// @brief Writes stage.json and renames the partial folder onto the final one
  /// (atomically exchanged with a previous artifact there, which is then removed).
  void commit(int threads);

  /// @brief Removes the partial folder (used when this run created it and failed on input).
  void discard();

 private:
  fs::path final_;
  fs::path partial_;
  Identity identity_;
  bool resumed_ = false;
  bool createdNow_ = false;
  std::vector<std::pair<std::string, double>> steps_;
  std::chrono::steady_clock::time_point start_;
};

/// @brief RAII timer that adds its lifetime to a StageOutput step.
class ScopedStep {
 public:
  ScopedStep(StageOutput* out, std::string name);
  ~ScopedStep();
  ScopedStep(const ScopedStep&) = delete;
  ScopedStep& operator=(const ScopedStep&) = delete;

 private:
  StageOutput* out_;
  std::string name_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace simulcap
