#include "base/Log.h"

#include <cstdio>

namespace simulcap {

namespace {
Verbosity gVerbosity = Verbosity::kNormal;

std::string formatDuration(double seconds) {
  const int s = static_cast<int>(seconds + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%d:%02d:%02d", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}
}  // namespace

void setVerbosity(Verbosity v) { gVerbosity = v; }
Verbosity verbosity() { return gVerbosity; }

void logInfo(const std::string& message) {
  if (gVerbosity >= Verbosity::kNormal) std::fprintf(stderr, "%s\n", message.c_str());
}
void logDebug(const std::string& message) {
  if (gVerbosity >= Verbosity::kVerbose) std::fprintf(stderr, "%s\n", message.c_str());
}
void logWarning(const std::string& message) {
  std::fprintf(stderr, "warning: %s\n", message.c_str());
}

Progress::Progress(std::string label, int total)
    : label_(std::move(label)),
      total_(total),
      start_(std::chrono::steady_clock::now()),
      lastPrint_(start_) {}

Progress::~Progress() {
  if (done_ > startDone_ || total_ == 0) print(true);
}

void Progress::setDone(int done) {
  done_ = done;
  startDone_ = done;
  if (done > 0)
    logInfo(label_ + ": resuming at " + std::to_string(done) + "/" + std::to_string(total_));
}

void Progress::tick(int n) {
  done_ += n;
  const auto now = std::chrono::steady_clock::now();
  if (now - lastPrint_ > std::chrono::milliseconds(500) || done_ == total_) {
    lastPrint_ = now;
    print(false);
  }
}

void Progress::print(bool final) {
  if (gVerbosity < Verbosity::kNormal) return;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const int work = done_ - startDone_;
  const double rate = elapsed > 0 ? work / elapsed : 0.0;
  if (final) {
    std::fprintf(stderr, "%s: %d/%d done in %s (%.1f/s)\n", label_.c_str(), done_, total_,
                 formatDuration(elapsed).c_str(), rate);
  } else {
    const double eta = rate > 0 ? (total_ - done_) / rate : 0.0;
    std::fprintf(stderr, "%s %d/%d  %.1f/s  elapsed %s  ETA %s\n", label_.c_str(), done_, total_,
                 rate, formatDuration(elapsed).c_str(), formatDuration(eta).c_str());
  }
}

}  // namespace simulcap
