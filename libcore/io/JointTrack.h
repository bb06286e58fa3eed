#pragma once
/// @file JointTrack.h
/// @brief Joint positions per frame as JSON (`gt/joints.json` of a sequence; a tracking
/// stage's `joints.json`), datasets/README.md:
///
///   {"names": [24 SMPL joint names], "first_frame": 0, "frames": [[[x, y, z] x 24], ...]}
///
/// "first_frame" (optional, default 0) is the sequence frame of frames[0], so a file may
/// cover part of a sequence; a sequence's ground truth covers all of it.

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace simulcap {

struct JointTrack {
  std::vector<std::string> names;  ///< 24 distinct names, SMPL's order
  int firstFrame = 0;              ///< sequence frame of frames[0]
  std::vector<std::array<Eigen::Vector3d, 24>> frames;
};

/// @brief Reads and checks a joint file: 24 distinct names, first_frame an integer >= 0,
/// every entry 24 joints of 3 finite numbers; with @p sequenceFrames >= 0 also that
/// [first_frame, first_frame + entries) lies within the sequence. InputError naming the
/// file and the problem otherwise.
JointTrack readJointTrack(const std::filesystem::path& file, int sequenceFrames = -1);

/// @brief The file's text (one line, trailing newline); std::invalid_argument for a wrong
/// name count or a negative first frame.
std::string jointTrackText(const JointTrack& track);

}  // namespace simulcap
