#include "stage/StageOutput.h"

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>

#include <cstdlib>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Log.h"

namespace simulcap {

namespace {

constexpr const char* kResumeFile = ".resume.json";
constexpr const char* kCheckpointDir = ".checkpoint";

OrderedJson identityJson(const StageOutput::Identity& id) {
  OrderedJson j;
  j["stage"] = id.stage;
  j["version"] = id.version;
  j["inputs"] = id.inputs;
  j["options"] = id.options;
  j["config"] = id.config;
  j["seed"] = id.seed;
  return j;
}

fs::path normalized(const fs::path& p) { return fs::weakly_canonical(fs::absolute(p)); }

/// @brief True if @p inner equals @p outer or lies below it.
bool isWithin(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

/// @brief Fault injection for resume tests: SIMULCAP_ABORT_AFTER_WRITES=N ends the process
/// abruptly (like a kill) after N files were written in this run.
void maybeAbortForTest() {
  static int remaining = [] {
    const char* env = std::getenv("SIMULCAP_ABORT_AFTER_WRITES");
    return env ? std::atoi(env) : -1;
  }();
  if (remaining < 0) return;
  if (--remaining <= 0) {
    std::fprintf(stderr, "SIMULCAP_ABORT_AFTER_WRITES reached: aborting as if killed\n");
    std::_Exit(137);
  }
}

}  // namespace

void StageOutput::checkTarget(const fs::path& finalDir, const std::vector<fs::path>& inputPaths) {
  if (finalDir.empty()) throw UsageError("--output must not be empty");
  if (fs::exists(finalDir) && !fs::is_directory(finalDir)) {
    throw InputError(finalDir, "output path is a file, not a folder");
  }
  const fs::path out = normalized(finalDir);
  for (const auto& in : inputPaths) {
    const fs::path ip = normalized(in);
    if (isWithin(ip, out) || isWithin(out, ip)) {
      throw InputError(finalDir, "output folder overlaps the input " + in.string() +
                                     "; outputs never overwrite inputs");
    }
  }
  if (fs::is_directory(finalDir) && !fs::is_empty(finalDir) &&
      !fs::exists(finalDir / "stage.json")) {
    throw InputError(finalDir,
                     "exists and is not a stage artifact (no stage.json); "
                     "refusing to replace it");
  }
  const fs::path parent = out.parent_path();
  if (!fs::is_directory(parent)) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw InputError(parent, "cannot create output parent folder: " + ec.message());
  }
}

StageOutput::StageOutput(fs::path finalDir, Identity identity,
                         const std::vector<fs::path>& inputPaths)
    : final_(std::move(finalDir)),
      identity_(std::move(identity)),
      start_(std::chrono::steady_clock::now()) {
  checkTarget(final_, inputPaths);
  partial_ = final_;
  partial_ += ".partial";
  const OrderedJson id = identityJson(identity_);
  if (fs::is_directory(partial_)) {
    bool same = false;
    if (fs::exists(partial_ / kResumeFile)) {
      try {
        same = readJsonFile(partial_ / kResumeFile) == id;
      } catch (const InputError&) {
        same = false;
      }
    }
    if (same) {
      resumed_ = true;
      logInfo("resuming from " + partial_.string());
      return;
    }
    logInfo("discarding " + partial_.string() + " (left by a run with other inputs or config)");
    fs::remove_all(partial_);
  } else if (fs::exists(partial_)) {
    throw InputError(partial_, "exists and is not a folder");
  }
  fs::create_directories(partial_);
  createdNow_ = true;
  writeJsonAtomic(partial_ / kResumeFile, id);
}

fs::path StageOutput::path(const std::string& rel) const {
  const fs::path p = partial_ / rel;
  fs::create_directories(p.parent_path());
  return p;
}

bool StageOutput::has(const std::string& rel) const { return fs::exists(partial_ / rel); }

void StageOutput::write(const std::string& rel,
                        const std::function<void(const fs::path&)>& writer) {
  writeFileAtomic(path(rel), writer);
  maybeAbortForTest();
}

void StageOutput::writeText(const std::string& rel, const std::string& text) {
  write(rel, [&](const fs::path& tmp) { writeTextFile(tmp, text); });
}

void StageOutput::writeJson(const std::string& rel, const OrderedJson& json) {
  writeText(rel, json.dump(2) + "\n");
}

FileSink StageOutput::sink() {
  FileSink s;
  s.write = [this](const std::string& rel, const std::function<void(const fs::path&)>& w) {
    write(rel, w);
  };
  s.has = [this](const std::string& rel) { return has(rel); };
  return s;
}

fs::path StageOutput::checkpointDir() const {
  const fs::path p = partial_ / kCheckpointDir;
  fs::create_directories(p);
  return p;
}

void StageOutput::addStepTime(const std::string& step, double seconds) {
  for (auto& [name, s] : steps_) {
    if (name == step) {
      s += seconds;
      return;
    }
  }
  steps_.emplace_back(step, seconds);
}

void StageOutput::commit(int threads) {
  OrderedJson manifest = identityJson(identity_);
  OrderedJson timing;
  timing["threads"] = threads;
  timing["resumed"] = resumed_;
  timing["total_s"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  OrderedJson steps = OrderedJson::object();
  for (const auto& [name, s] : steps_) steps[name] = s;
  timing["steps_s"] = steps;
  manifest["timing"] = timing;
  writeJsonAtomic(partial_ / "stage.json", manifest);
  fs::remove(partial_ / kResumeFile);
  fs::remove_all(partial_ / kCheckpointDir);

  if (fs::exists(final_)) {
    // Swap the finished folder with the previous artifact in one step, then drop the old.
    if (::renameat2(AT_FDCWD, partial_.c_str(), AT_FDCWD, final_.c_str(), RENAME_EXCHANGE) == 0) {
      fs::remove_all(partial_);  // now holds the previous artifact
    } else {
      // File systems without RENAME_EXCHANGE: move the old artifact aside first (a reader
      // may briefly see no folder, never a mixed one).
      fs::path old = final_;
      old += ".old";
      fs::remove_all(old);
      fs::rename(final_, old);
      fs::rename(partial_, final_);
      fs::remove_all(old);
    }
  } else {
    fs::rename(partial_, final_);
  }
  logInfo("wrote " + final_.string());
}

void StageOutput::discard() {
  std::error_code ec;
  fs::remove_all(partial_, ec);
}

ScopedStep::ScopedStep(StageOutput* out, std::string name)
    : out_(out), name_(std::move(name)), start_(std::chrono::steady_clock::now()) {}

ScopedStep::~ScopedStep() {
  if (out_) {
    out_->addStepTime(
        name_, std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
  }
}

}  // namespace simulcap
