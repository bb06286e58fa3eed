#pragma once
/// @file Log.h
/// @brief Messages and progress on stderr, with a process-wide verbosity.

#include <chrono>
#include <string>

namespace simulcap {

enum class Verbosity { kQuiet = 0, kNormal = 1, kVerbose = 2 };

void setVerbosity(Verbosity v);
Verbosity verbosity();

/// @brief One line on stderr unless --quiet.
void logInfo(const std::string& message);
/// @brief One line on stderr with --verbose only.
void logDebug(const std::string& message);
/// @brief One line on stderr always ("warning: ..." prefix).
void logWarning(const std::string& message);

/// @brief Progress of a loop over n items: "label 12/300  24.1/s  ETA 0:12" on stderr,
/// at most a few lines per second, and a closing line with the total time.
class Progress {
 public:
  Progress(std::string label, int total);
  ~Progress();
  /// @brief Marks one more item done (or sets the count when resuming).
  void tick(int n = 1);
  void setDone(int done);
  int done() const { return done_; }

 private:
  void print(bool final);
  std::string label_;
  int total_;
  int done_ = 0;
  int startDone_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point lastPrint_;
};

}  // namespace simulcap
