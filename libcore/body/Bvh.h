#pragma once
/// @file Bvh.h
/// @brief Biovision hierarchy (BVH) motion capture files: reader and forward kinematics.
///
/// Any standard file is accepted: HIERARCHY with one or more ROOTs, JOINT and End Site
/// blocks, OFFSET, CHANNELS with any count and order of X/Y/Zposition and X/Y/Zrotation,
/// then MOTION with "Frames:" and "Frame Time:" and one line of channel values per frame.
/// Line endings may be LF, CRLF, CR or a mix; tokens are separated by spaces or tabs.
///
/// Conventions (those of the format):
///  - the local transform of a joint is T(offset) * R, with R the product of the rotation
///    channels in the order they are listed (CHANNELS ... Zrotation Yrotation Xrotation
///    gives R = Rz * Ry * Rx, so the last listed rotation applies first), angles in degrees;
///  - position channels replace the matching component of OFFSET (for CMU files the root
///    OFFSET is zero, so replacing and adding agree);
///  - the rest pose is all channels zero: every joint's global orientation is then the
///    identity and the joints sit at the summed offsets.
/// End Sites are kept as joints without channels (named "<parent>_End"), because the
/// direction of the last bone of a chain (head, toes, fingers) is needed by retargeting.

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace simulcap {

/// @brief One channel of a BVH joint.
enum class BvhChannel : std::uint8_t {
  kXposition = 0, kYposition, kZposition, kXrotation, kYrotation, kZrotation
};

/// @brief "Xposition", ..., "Zrotation".
const char* bvhChannelName(BvhChannel channel);

/// @brief One joint of the hierarchy (End Sites included, with no channels).
struct BvhJoint {
  std::string name;
  int parent = -1;                           ///< index into BvhMotion::joints, -1 for a root
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< rest offset from the parent, file units
  std::vector<BvhChannel> channels;          ///< in file order
  int firstChannel = 0;                      ///< index of channels[0] within a frame's values
  bool endSite = false;
  int line = 0;                              ///< line of its ROOT/JOINT/End Site keyword
};

/// @brief A parsed BVH file: hierarchy (parents precede children, file order) and motion.
struct BvhMotion {
  std::vector<BvhJoint> joints;
  double frameTime = 0.0;        ///< seconds per frame
  int frameCount = 0;
  int channelCount = 0;          ///< values per frame
  std::vector<double> values;    ///< frameCount x channelCount, row-major, file units/degrees
  std::filesystem::path source;  ///< file it was read from (for messages)

  /// @brief Channel values of frame @p f (channelCount numbers).
  const double* frame(int f) const { return values.data() + static_cast<size_t>(f) * channelCount; }
  double* frame(int f) { return values.data() + static_cast<size_t>(f) * channelCount; }
  /// @brief Index of the joint named @p name (exact match), or -1.
  int findJoint(const std::string& name) const;
  /// @brief 1 / frameTime.
  double fps() const { return frameTime > 0.0 ? 1.0 / frameTime : 0.0; }
};

/// @brief Reads a BVH file. Throws InputError naming the file and the line for: a missing
/// or invalid channel count, an unknown channel name, malformed or non-finite numbers,
/// unbalanced braces, a missing or invalid Frames / Frame Time header, a MOTION block with
/// fewer frames than declared, or a frame line with too few (or too many) values.
BvhMotion readBvh(const std::filesystem::path& path);

/// @brief Parses BVH @p text; errors name @p source (used as the file name).
BvhMotion parseBvh(const std::string& text, const std::filesystem::path& source);

/// @brief Writes @p motion as BVH text (tabs, LF, 6 decimals): a round trip through
/// parseBvh reproduces the hierarchy and the values to that precision.
std::string formatBvh(const BvhMotion& motion);

/// @brief Rotation matrix of the rotation channels of @p joint in frame values @p frame
/// (degrees, composed in the listed order); identity for a joint without rotations.
Eigen::Matrix3d bvhLocalRotation(const BvhJoint& joint, const double* frame);

/// @brief Local transform T(offset with position channels) * R of @p joint.
Eigen::Isometry3d bvhLocalTransform(const BvhJoint& joint, const double* frame);

/// @brief Global transforms of every joint for channel values @p frame; @p out is resized
/// to the joint count (reuse it across frames to avoid allocations).
void bvhGlobalTransforms(const BvhMotion& motion, const double* frame,
                         std::vector<Eigen::Isometry3d>& out);

/// @brief Global transforms of every joint in frame @p f (0-based).
std::vector<Eigen::Isometry3d> bvhGlobalTransforms(const BvhMotion& motion, int f);

/// @brief Rest-pose global positions of every joint (summed offsets, file units).
std::vector<Eigen::Vector3d> bvhRestPositions(const BvhMotion& motion);

}  // namespace simulcap
