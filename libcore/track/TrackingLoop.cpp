#include "track/TrackingLoop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "base/Error.h"
#include "base/Json.h"
#include "body/Kinematics.h"
#include "config/Config.h"

namespace simulcap {

const char* const kFrameTableHeader =
    "frame,e_data_m2,e_behind_m2,e_prior,data_pairs,behind_pairs,visible_vertices,"
    "data_rms_m,explained_share,iterations,failed,recovered,ms\n";

std::string frameTableRow(const FrameTrackRecord& rec, double ms) {
  char row[256];
  std::snprintf(row, sizeof row, "%d,%.6e,%.6e,%.3f,%d,%d,%d,%.6f,%.4f,%d,%d,%d,%.1f\n", rec.frame,
                rec.energies.data, rec.energies.behind, rec.energies.prior, rec.energies.dataPairs,
                rec.energies.behindPairs, rec.energies.visibleVertices, rec.dataRms(), rec.energies.explainedShare,
                rec.iterations, rec.failed ? 1 : 0, rec.recovered ? 1 : 0, ms);
  return row;
}

TrackFailureParams TrackFailureParams::fromConfig(const Config& c) {
  TrackFailureParams p;
  p.dataRatio = c.get<double>("track.failure_data_ratio");
  p.behindShare = c.get<double>("track.failure_behind_share");
  p.priorEnergy = c.get<double>("track.failure_prior");
  p.history = c.get<int>("track.failure_history");
  p.recoveryRounds = c.get<int>("track.recovery_rounds");
  p.velocity = c.get<double>("track.prediction_velocity");
  p.explainedShare = c.get<double>("track.failure_explained_share");
  p.explainedDrop = c.get<double>("track.failure_explained_drop");
  p.holdWhenLost = c.get<bool>("track.hold_when_lost");
  p.searchAlways = c.get<bool>("track.recovery_search_always");
  p.searchYawsDeg = c.get<std::vector<double>>("track.recovery_search_yaws_deg");
  p.maxTurnDegPerFrame = c.get<double>("track.recovery_max_turn_deg_per_frame");
  p.maxTurnDeg = c.get<double>("track.recovery_max_turn_deg");
  const std::string problem = p.validate();
  if (!problem.empty()) throw UsageError("config: " + problem);
  return p;
}

std::string TrackFailureParams::validate() const {
  if (!(dataRatio > 1) || !std::isfinite(dataRatio)) return "track.failure_data_ratio must be > 1";
  if (!(behindShare > 0 && behindShare <= 1)) return "track.failure_behind_share must lie in (0, 1]";
  if (!std::isfinite(priorEnergy)) return "track.failure_prior must be finite";
  if (history < 1) return "track.failure_history must be >= 1";
  if (recoveryRounds < 0) return "track.recovery_rounds must be >= 0";
  if (!(explainedShare >= 0 && explainedShare <= 1)) return "track.failure_explained_share must lie in [0, 1]";
  if (!(explainedDrop > 0 && explainedDrop <= 1)) return "track.failure_explained_drop must lie in (0, 1]";
  for (double y : searchYawsDeg) {
    if (!std::isfinite(y)) return "track.recovery_search_yaws_deg must be finite";
  }
  if (!(velocity >= 0 && velocity <= 1)) return "track.prediction_velocity must lie in [0, 1]";
  if (!(maxTurnDegPerFrame > 0) || !std::isfinite(maxTurnDegPerFrame)) return "track.recovery_max_turn_deg_per_frame must be finite and > 0";
  if (!(maxTurnDeg > 0) || !std::isfinite(maxTurnDeg)) return "track.recovery_max_turn_deg must be finite and > 0";
  return "";
}

BodyTrackingLoop::BodyTrackingLoop(BodyTracker& tracker, const TrackFailureParams& params)
    : tracker_(tracker), params_(params) {}

void BodyTrackingLoop::reset(const BodyPose& pose) {
  current_ = lastGood_ = pose;
  hasPrevious_ = false;
  framesSinceGood_ = 0;
  recentRms_.clear();
  recentExplained_.clear();
}

BodyPose BodyTrackingLoop::predict(const BodyPose& previous, const BodyPose& current,
                                   double share) {
  BodyPose p = current;
  for (int k = 0; k < kJointCount; ++k) {
    const Eigen::Matrix3d Rc = axisAngleToMatrix(current.rotations[k]);
    const Eigen::Vector3d step =
        matrixToAxisAngle(Rc * axisAngleToMatrix(previous.rotations[k]).transpose());
    p.rotations[k] = matrixToAxisAngle(axisAngleToMatrix(share * step) * Rc);
  }
  p.translation = current.translation + share * (current.translation - previous.translation);
  return p;
}

namespace {

double median(const std::deque<double>& values) {
  std::vector<double> sorted(values.begin(), values.end());
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  return sorted[sorted.size() / 2];
}

}  // namespace

BodyPose BodyTrackingLoop::turnedAboutVertical(const BodyPose& pose, double yawRad) {
  BodyPose p = pose;  // the root turns about its own posed position: translation unchanged
  p.rotations[0] = matrixToAxisAngle(axisAngleToMatrix(Eigen::Vector3d(0, yawRad, 0)) *
                                     axisAngleToMatrix(pose.rotations[0]));
  return p;
}

double BodyTrackingLoop::searchScore(const BodyTrackEnergies& e) { return 1.0 - e.explainedShare; }

bool BodyTrackingLoop::looksFailed(const BodyTrackEnergies& e) const {
  if (e.explainedShare < params_.explainedShare) return true;
  if (e.visibleVertices > 0 && e.behindPairs > params_.behindShare * e.visibleVertices) return true;
  if (e.prior > params_.priorEnergy) return true;
  if (e.dataPairs == 0) return true;
  if (recentRms_.empty()) return false;
  if (e.explainedShare < median(recentExplained_) - params_.explainedDrop) return true;
  return std::sqrt(e.data / e.dataPairs) > params_.dataRatio * median(recentRms_);
}

BodyTrackResult BodyTrackingLoop::recover(const DepthObservation& obs, const BodyTrackResult& tracked,
                                          FrameTrackRecord& rec) {
  const double maxTurn =
      std::min(params_.maxTurnDeg, params_.maxTurnDegPerFrame * framesSinceGood_) * M_PI / 180.0;
  auto plausible = [&](const BodyTrackResult& c) { return facingTurn(c.pose, lastGood_) <= maxTurn; };
  BodyTrackResult again = tracker_.fit(obs, lastGood_, params_.recoveryRounds);
  rec.iterations += again.iterations;
  bool passed = plausible(again) && !looksFailed(again.energies);
  // Nothing passing: the least bad of the tracked pose, the recovery, the turned fits and
  // the held last good pose (by searchScore; the plausible turns only) carries the frame.
  BodyTrackResult fallback = tracked;
  auto consider = [&](const BodyTrackResult& c) {
    if (plausible(c) && searchScore(c.energies) < searchScore(fallback.energies)) fallback = c;
  };
  consider(again);
  if (!passed || params_.searchAlways) {  // the wider search: the best passing result kept
    double best = passed ? searchScore(again.energies) : 0.0;
    for (double yaw : params_.searchYawsDeg) {
      const BodyTrackResult turned =
          tracker_.fit(obs, turnedAboutVertical(lastGood_, yaw * M_PI / 180.0), params_.recoveryRounds);
      rec.iterations += turned.iterations;
      consider(turned);
      if (!plausible(turned) || looksFailed(turned.energies)) continue;
      const double score = searchScore(turned.energies);
      if (!passed || score < best) again = turned, best = score, passed = true;
    }
  }
  if (passed) {
    rec.recovered = true;
    ++recoveries_;
    return again;
  }
  BodyTrackResult held;  // lost
  held.pose = lastGood_;
  held.energies = tracker_.evaluate(obs, lastGood_);
  consider(held);
  return params_.holdWhenLost ? held : fallback;
}

FrameTrackRecord BodyTrackingLoop::step(int frame, const DepthObservation& obs) {
  FrameTrackRecord rec;
  rec.frame = frame;
  const BodyPose start = hasPrevious_ ? predict(previous_, current_, params_.velocity) : current_;
  ++framesSinceGood_;
  BodyTrackResult r = tracker_.track(obs, start);
  rec.iterations = r.iterations;
  if (looksFailed(r.energies)) {
    rec.failed = true;
    ++failures_;
    r = recover(obs, r, rec);
  }
  rec.energies = r.energies;
  previous_ = current_;
  current_ = r.pose;
  hasPrevious_ = !rec.failed;  // no velocity across a jump: the next frame starts at rest
  if (!rec.failed || rec.recovered) {
    lastGood_ = current_;
    framesSinceGood_ = 0;
    recentRms_.push_back(rec.dataRms());
    recentExplained_.push_back(rec.energies.explainedShare);
    while (static_cast<int>(recentRms_.size()) > params_.history) {  // the two run in step
      recentRms_.pop_front();
      recentExplained_.pop_front();
    }
  }
  return rec;
}

TrackingLoopState BodyTrackingLoop::state() const {
  TrackingLoopState s;
  s.previous = previous_;
  s.current = current_;
  s.lastGood = lastGood_;
  s.hasPrevious = hasPrevious_;
  s.recentRms.assign(recentRms_.begin(), recentRms_.end());
  s.recentExplained.assign(recentExplained_.begin(), recentExplained_.end());
  s.failures = failures_;
  s.recoveries = recoveries_;
  s.framesSinceGood = framesSinceGood_;
  return s;
}

void BodyTrackingLoop::restore(const TrackingLoopState& s) {
  previous_ = s.previous;
  current_ = s.current;
  lastGood_ = s.lastGood;
  hasPrevious_ = s.hasPrevious;
  recentRms_.assign(s.recentRms.begin(), s.recentRms.end());
  recentExplained_.assign(s.recentExplained.begin(), s.recentExplained.end());
  failures_ = s.failures;
  recoveries_ = s.recoveries;
  framesSinceGood_ = s.framesSinceGood;
}

namespace {

OrderedJson poseJson(const BodyPose& p) {
  const Eigen::Matrix<double, 75, 1> v = p.toVector();
  return OrderedJson(std::vector<double>(v.data(), v.data() + 75));
}

/// @brief A pose from @p value (75 finite numbers), else InputError naming @p file and @p what.
BodyPose poseFromJson(const OrderedJson& value, const std::string& what, const std::filesystem::path& file) {
  if (!value.is_array() || value.size() != 75) throw InputError(file, what + ": expected 75 numbers");
  Eigen::Matrix<double, 75, 1> x;
  for (int i = 0; i < 75; ++i) {
    if (!value[i].is_number() || !std::isfinite(value[i].get<double>())) {
      throw InputError(file, what + ": not a finite number");
    }
    x[i] = value[i].get<double>();
  }
  return BodyPose::fromVector(x);
}

BodyPose poseField(const OrderedJson& j, const char* key, const std::filesystem::path& file) {
  if (!j.is_object() || !j.contains(key)) throw InputError(file, std::string("missing field \"") + key + "\"");
  return poseFromJson(j.at(key), key, file);
}

OrderedJson stateJson(const TrackingLoopState& s) {
  OrderedJson j;
  j["previous"] = poseJson(s.previous);
  j["current"] = poseJson(s.current);
  j["last_good"] = poseJson(s.lastGood);
  j["has_previous"] = s.hasPrevious;
  j["recent_data_rms"] = s.recentRms;
  j["recent_explained"] = s.recentExplained;
  j["failures"] = s.failures;
  j["recoveries"] = s.recoveries;
  j["frames_since_good"] = s.framesSinceGood;
  return j;
}

TrackingLoopState stateFromJson(const OrderedJson& j, const std::filesystem::path& file) {
  TrackingLoopState s;
  s.previous = poseField(j, "previous", file);
  s.current = poseField(j, "current", file);
  s.lastGood = poseField(j, "last_good", file);
  s.hasPrevious = jsonField<bool>(j, "has_previous", file);
  s.recentRms = jsonField<std::vector<double>>(j, "recent_data_rms", file);
  s.recentExplained = jsonField<std::vector<double>>(j, "recent_explained", file);
  if (s.recentExplained.size() != s.recentRms.size()) {
    throw InputError(file, "recent_data_rms and recent_explained differ in length");
  }
  s.failures = jsonField<int>(j, "failures", file);
  s.recoveries = jsonField<int>(j, "recoveries", file);
  s.framesSinceGood = jsonField<int>(j, "frames_since_good", file);
  if (s.framesSinceGood < 0) throw InputError(file, "frames_since_good is negative");
  return s;
}

}  // namespace

void writeTrackingCheckpoint(const std::filesystem::path& path, const TrackingCheckpoint& c) {
  OrderedJson j;
  j["next_frame"] = c.nextFrame;
  j["loop"] = stateJson(c.loop);
  j["poses"] = OrderedJson::array();
  for (const BodyPose& p : c.poses) j["poses"].push_back(poseJson(p));
  j["rows"] = c.rows;
  j["shape"] = c.shape;
  writeJsonAtomic(path, j);
}

TrackingCheckpoint readTrackingCheckpoint(const std::filesystem::path& path) {
  const OrderedJson j = readJsonFile(path);
  TrackingCheckpoint c;
  c.nextFrame = jsonField<int>(j, "next_frame", path);
  if (!j.contains("loop") || !j.contains("poses") || !j["poses"].is_array() || !j.contains("rows") ||
      !j["rows"].is_array()) {
    throw InputError(path, "missing loop, poses or rows");
  }
  c.loop = stateFromJson(j["loop"], path);
  for (const OrderedJson& p : j["poses"]) {
    c.poses.push_back(poseFromJson(p, "pose " + std::to_string(c.poses.size()), path));
  }
  for (const OrderedJson& r : j["rows"]) {
    if (!r.is_string()) throw InputError(path, "a row that is not a string");
    c.rows.push_back(r.get<std::string>());
  }
  if (j.contains("shape")) {
    if (!j["shape"].is_array()) throw InputError(path, "shape is not an array");
    for (const OrderedJson& b : j["shape"]) {
      if (!b.is_number() || !std::isfinite(b.get<double>())) throw InputError(path, "a shape coefficient that is not a finite number");
      c.shape.push_back(b.get<double>());
    }
  }
  return c;
}

}  // namespace simulcap
