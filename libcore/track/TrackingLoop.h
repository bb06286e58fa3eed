#pragma once
/// @file TrackingLoop.h
/// @brief The per-frame loop around BodyTracker that stages and the real-time mode share:
/// a constant-velocity prediction, the frame's track(), an online failure check from the
/// energies alone (never ground truth) and, on failure, a recovery by the coarse-to-fine
/// fit() from the last good pose.
///
/// Failure: the data RMS (sqrt(E_data / pairs)) above `failure_data_ratio` times the median
/// of the last good frames' (the sensor's noise sets the level, so an absolute threshold
/// would not carry across distances), or more than `failure_behind_share` of the visible
/// vertices in front of the depth, or the prior's energy above `failure_prior`. A recovery
/// is kept when it passes the same check; a frame whose recovery fails too is lost and holds
/// the last good pose (following the lower-energy wrong fit frame after frame wandered off
/// the person: on `short` seed 5 it ended 2 m away with no data pair left), from which the
/// next frame recovers again. After a failure the next prediction has no
/// velocity (the jump is not extrapolated).

#include <cmath>
#include <deque>
#include <string>

#include "track/BodyTracker.h"

namespace simulcap {

class Config;

struct TrackFailureParams {
  double dataRatio = 1.6;     ///< data RMS above this times the recent median: failed
  double behindShare = 0.10;  ///< share of visible vertices behind-paired: failed
  double priorEnergy = 2000;  ///< prior energy above this: failed (CMU held-out medians 82-505)
  int history = 10;           ///< good frames in the median
  int recoveryRounds = 2;     ///< track() rounds of the recovery fit after root and torso
  double velocity = 1.0;      ///< share of the last frame's motion the prediction repeats

  static TrackFailureParams fromConfig(const Config& config);
  std::string validate() const;
};

struct FrameTrackRecord {
  int frame = 0;
  BodyTrackEnergies energies;
  int iterations = 0;
  bool failed = false;     ///< the tracked pose failed the check
  bool recovered = false;  ///< ... and the recovery passed it
  double dataRms() const {
    return energies.dataPairs ? std::sqrt(energies.data / energies.dataPairs) : 0.0;
  }
};

/// @brief The header line of track-body's frames.csv (also written by its oracle).
extern const char* const kFrameTableHeader;
/// @brief One frames.csv line: @p rec's terms, pairs, iterations and flags, and @p ms.
std::string frameTableRow(const FrameTrackRecord& rec, double ms);

class BodyTrackingLoop {
 public:
  BodyTrackingLoop(BodyTracker& tracker, const TrackFailureParams& params);

  /// @brief Starts at @p pose (the fitted first frame): no velocity yet.
  void reset(const BodyPose& pose);
  /// @brief Tracks the next frame (@p frame is recorded only).
  FrameTrackRecord step(int frame, const DepthObservation& obs);

  const BodyPose& pose() const { return current_; }
  int failures() const { return failures_; }
  int recoveries() const { return recoveries_; }

  /// @brief Constant velocity on SO(3) per joint: the rotation from @p previous to
  /// @p current applied once more, scaled by @p share (left, in the parent's frame);
  /// translation t + share (t - t_prev).
  static BodyPose predict(const BodyPose& previous, const BodyPose& current, double share = 1.0);
  /// @brief The failure check of the file comment against the loop's recent history.
  bool looksFailed(const BodyTrackEnergies& e) const;

 private:
  BodyTracker& tracker_;
  TrackFailureParams params_;
  BodyPose previous_, current_, lastGood_;
  bool hasPrevious_ = false;
  std::deque<double> recentRms_;
  int failures_ = 0, recoveries_ = 0;
};

}  // namespace simulcap
