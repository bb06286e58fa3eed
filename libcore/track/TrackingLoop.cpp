#include "track/TrackingLoop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "base/Error.h"
#include "body/Kinematics.h"
#include "config/Config.h"

namespace simulcap {

const char* const kFrameTableHeader =
    "frame,e_data_m2,e_behind_m2,e_prior,data_pairs,behind_pairs,visible_vertices,"
    "data_rms_m,iterations,failed,recovered,ms\n";

std::string frameTableRow(const FrameTrackRecord& rec, double ms) {
  char row[256];
  std::snprintf(row, sizeof row, "%d,%.6e,%.6e,%.3f,%d,%d,%d,%.6f,%d,%d,%d,%.1f\n", rec.frame,
                rec.energies.data, rec.energies.behind, rec.energies.prior, rec.energies.dataPairs,
                rec.energies.behindPairs, rec.energies.visibleVertices, rec.dataRms(),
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
  if (!(velocity >= 0 && velocity <= 1)) return "track.prediction_velocity must lie in [0, 1]";
  return "";
}

BodyTrackingLoop::BodyTrackingLoop(BodyTracker& tracker, const TrackFailureParams& params)
    : tracker_(tracker), params_(params) {}

void BodyTrackingLoop::reset(const BodyPose& pose) {
  current_ = lastGood_ = pose;
  hasPrevious_ = false;
  recentRms_.clear();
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

bool BodyTrackingLoop::looksFailed(const BodyTrackEnergies& e) const {
  if (e.visibleVertices > 0 && e.behindPairs > params_.behindShare * e.visibleVertices) return true;
  if (e.prior > params_.priorEnergy) return true;
  if (e.dataPairs == 0) return true;
  if (recentRms_.empty()) return false;
  std::vector<double> sorted(recentRms_.begin(), recentRms_.end());
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  return std::sqrt(e.data / e.dataPairs) > params_.dataRatio * sorted[sorted.size() / 2];
}

FrameTrackRecord BodyTrackingLoop::step(int frame, const DepthObservation& obs) {
  FrameTrackRecord rec;
  rec.frame = frame;
  const BodyPose start = hasPrevious_ ? predict(previous_, current_, params_.velocity) : current_;
  BodyTrackResult r = tracker_.track(obs, start);
  rec.iterations = r.iterations;
  if (looksFailed(r.energies)) {
    rec.failed = true;
    ++failures_;
    BodyTrackResult again = tracker_.fit(obs, lastGood_, params_.recoveryRounds);
    rec.iterations += again.iterations;
    if (!looksFailed(again.energies)) {
      rec.recovered = true;
      ++recoveries_;
      r = again;
    } else {  // lost: hold the last good pose rather than follow a wrong fit away
      r.pose = lastGood_;
      r.energies = tracker_.evaluate(obs, lastGood_);
    }
  }
  rec.energies = r.energies;
  previous_ = current_;
  current_ = r.pose;
  hasPrevious_ = !rec.failed;  // no velocity across a jump: the next frame starts at rest
  if (!rec.failed || rec.recovered) {
    lastGood_ = current_;
    recentRms_.push_back(rec.dataRms());
    while (static_cast<int>(recentRms_.size()) > params_.history) recentRms_.pop_front();
  }
  return rec;
}

}  // namespace simulcap
