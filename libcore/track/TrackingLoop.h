#pragma once
/// @file TrackingLoop.h
/// @brief The per-frame loop around BodyTracker that stages and the real-time mode share:
/// a constant-velocity prediction, the frame's track(), an online failure check from the
/// energies alone (never ground truth) and, on failure, a recovery by the coarse-to-fine
/// fit() from the last good pose and a wider search.
///
/// Failure, any of:
///  - less than `failure_explained_share` of the person's depth explained by the body (a
///    vertex within `explained_m`), or less than the recent good frames' median share by
///    `failure_explained_drop`: a track off the person leaves depth unexplained;
///  - the data RMS (sqrt(E_data / pairs)) above `failure_data_ratio` times the median of
///    the last good frames' (the sensor's noise sets the level, so an absolute threshold
///    would not carry across distances);
///  - more than `failure_behind_share` of the visible vertices in front of the depth;
///  - the prior's energy above `failure_prior`.
///
/// Recovery: fit() from the last good pose, and (always, or only when that fails the check:
/// `recovery_search_always`) fit() from the last good pose turned about the vertical by each
/// of `recovery_search_yaws_deg`; the passing result that explains the most depth is kept.
/// When none passes, the frame takes the candidate (tracked, recovered, turned, or the last
/// good pose held) that explains the most depth; `hold_when_lost` holds the last good pose
/// instead (following a wrong fit that only minimised the energy wandered off the person:
/// on `short` seed 5 it ended 2 m away, which the explained share now penalises). A
/// candidate facing more than `recovery_max_turn_deg_per_frame` times the frames since the
/// last good one (and more than `recovery_max_turn_deg` in all) away from the last good
/// pose neither passes nor carries the frame: a body turned half round explains the depth
/// as well as the right one, and on `default` seed 7 the search took such fits (402-418 mm
/// off, 228 lost frames, two unrecovered runs; with the gate 8 lost, none unrecovered).
/// After a failure the next prediction has no velocity (the jump is not extrapolated).

#include <cmath>
#include <deque>
#include <filesystem>
#include <string>
#include <vector>

#include "track/BodyTracker.h"

namespace simulcap {

class Config;

struct TrackFailureParams {
  double dataRatio = 1.6;     ///< data RMS above this times the recent median: failed
  double behindShare = 0.10;  ///< share of visible vertices behind-paired: failed
  double priorEnergy = 2000;  ///< prior energy above this: failed (CMU held-out medians 82-505)
  double explainedShare = 0.93; ///< less of the depth explained by the body: failed
  double explainedDrop = 0.05;  ///< ... or this much less than the recent median share
  /// A frame nothing recovers holds the last good pose (true) or takes the least bad
  /// candidate by searchScore (false).
  bool holdWhenLost = false;
  /// The wider search when recovering from the last good pose fails too: the fit is also
  /// started from the last good pose turned about the vertical by each of these (degrees),
  /// and the best passing result (least unexplained depth) is kept.
  std::vector<double> searchYawsDeg{-90, -45, 45, 90, 180};
  /// A recovery result (or fallback) facing more than this many degrees per frame since the
  /// last good frame away from the last good pose is refused: the back of a body turned
  /// half round explains the depth of its front about as well, so the depth alone cannot
  /// choose, but a person does not turn half round between two frames.
  double maxTurnDegPerFrame = 45.0;
  /// ... and one facing more than this away from it, however many frames were lost.
  double maxTurnDeg = 90.0;
  /// The wider search on every failed frame (true), or only when the recovery from the last
  /// good pose fails the check too (false).
  bool searchAlways = false;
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

/// @brief Everything the loop carries from one frame to the next: a checkpoint of it
/// resumes a run to the same poses (the tracker itself keeps no state across frames).
struct TrackingLoopState {
  BodyPose previous, current, lastGood;
  bool hasPrevious = false;
  std::vector<double> recentRms, recentExplained;
  int failures = 0, recoveries = 0;
  int framesSinceGood = 0;
};

/// @brief A run's checkpoint after frame nextFrame - 1: the loop's state, the poses so far
/// and any per-frame text rows (track-body's frames.csv lines).
struct TrackingCheckpoint {
  int nextFrame = 0;
  TrackingLoopState loop;
  std::vector<BodyPose> poses;
  std::vector<std::string> rows;
  std::vector<double> shape;  ///< the tracker's shape coefficients (fitted on the first frame)
};

/// @brief Writes @p checkpoint atomically as JSON (doubles round-trip exactly).
void writeTrackingCheckpoint(const std::filesystem::path& path, const TrackingCheckpoint& checkpoint);
/// @brief Reads a checkpoint; InputError naming @p path on a malformed one.
TrackingCheckpoint readTrackingCheckpoint(const std::filesystem::path& path);

class BodyTrackingLoop {
 public:
  BodyTrackingLoop(BodyTracker& tracker, const TrackFailureParams& params);

  /// @brief Starts at @p pose (the fitted first frame): no velocity yet.
  void reset(const BodyPose& pose);
  /// @brief Tracks the next frame (@p frame is recorded only).
  FrameTrackRecord step(int frame, const DepthObservation& obs);

  const BodyPose& pose() const { return current_; }
  TrackingLoopState state() const;
  void restore(const TrackingLoopState& state);
  int failures() const { return failures_; }
  int recoveries() const { return recoveries_; }

  /// @brief Constant velocity on SO(3) per joint: the rotation from @p previous to
  /// @p current applied once more, scaled by @p share (left, in the parent's frame);
  /// translation t + share (t - t_prev).
  static BodyPose predict(const BodyPose& previous, const BodyPose& current, double share = 1.0);
  /// @brief @p pose turned by @p yawRad about the world's vertical (y) through its pelvis.
  static BodyPose turnedAboutVertical(const BodyPose& pose, double yawRad);
  /// @brief The wide search's score of a fit (lower is better): the share of the depth
  /// it leaves unexplained. (Adding the share of visible vertices in front of the depth
  /// made a 58 mm wrong fit of a quarter turn beat the right one on a noisy render.)
  static double searchScore(const BodyTrackEnergies& e);
  /// @brief The failure check of the file comment against the loop's recent history.
  bool looksFailed(const BodyTrackEnergies& e) const;

 private:
  /// @brief The recovery of a failed frame (file comment); counts into @p rec.
  BodyTrackResult recover(const DepthObservation& obs, const BodyTrackResult& tracked,
                          FrameTrackRecord& rec);

  BodyTracker& tracker_;
  TrackFailureParams params_;
  BodyPose previous_, current_, lastGood_;
  bool hasPrevious_ = false;
  std::deque<double> recentRms_, recentExplained_;
  int failures_ = 0, recoveries_ = 0;
  int framesSinceGood_ = 0;  ///< frames since lastGood_ was set (1 on the frame after it)
};

}  // namespace simulcap
