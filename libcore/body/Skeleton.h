#pragma once
/// @file Skeleton.h
/// @brief SMPL's 24-joint kinematic tree, the body-part labels and the pose vector.
///
/// Body frame (as SMPL): y up, z forward (the direction the body faces), x towards the
/// body's left; metres. The rest pose is SMPL's T-pose: all joint rotations zero. A pose
/// is one axis-angle rotation per joint, relative to the parent in the rest pose, plus
/// a global translation of the root (pelvis), as in SMPL, so that a converted SMPL model,
/// the pose prior and retargeted motion capture all agree.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace simulcap {

inline constexpr int kJointCount = 24;

/// @brief SMPL's joint order.
enum Joint : int {
  kPelvis = 0, kLeftHip, kRightHip, kSpine1, kLeftKnee, kRightKnee, kSpine2, kLeftAnkle,
  kRightAnkle, kSpine3, kLeftFoot, kRightFoot, kNeck, kLeftCollar, kRightCollar, kHead,
  kLeftShoulder, kRightShoulder, kLeftElbow, kRightElbow, kLeftWrist, kRightWrist,
  kLeftHand, kRightHand
};

/// @brief "pelvis", "left_hip", ... in SMPL's order.
extern const std::array<const char*, kJointCount> kJointNames;
/// @brief Parent of each joint (-1 for the pelvis); parents precede children.
extern const std::array<int, kJointCount> kJointParents;

/// @brief Index of a joint name, or -1.
int jointIndex(const std::string& name);

/// @brief Per-vertex body-part labels (garment construction, parsing initialisation).
enum class BodyPart : std::uint8_t {
  kHead = 0, kNeck, kTorso, kLeftUpperArm, kRightUpperArm, kLeftForearm, kRightForearm,
  kLeftHand, kRightHand, kPelvis, kLeftThigh, kRightThigh, kLeftShin, kRightShin,
  kLeftFoot, kRightFoot, kCount
};
extern const std::array<const char*, static_cast<int>(BodyPart::kCount)> kBodyPartNames;

/// @brief A body pose: axis-angle rotation of each joint relative to its parent (radians,
/// rest = T-pose = zero) and the root translation (metres), in SMPL's convention: the
/// posed root joint lands at J_pelvis(rest, shape) + translation.
struct BodyPose {
  std::array<Eigen::Vector3d, kJointCount> rotations;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  BodyPose() { rotations.fill(Eigen::Vector3d::Zero()); }
  /// @brief The 72 rotation numbers then 3 translation numbers (SMPL's pose layout + trans).
  Eigen::Matrix<double, 75, 1> toVector() const;
  static BodyPose fromVector(const Eigen::Matrix<double, 75, 1>& v);
};

/// @brief A pose per frame at a fixed rate (retargeted motion capture, tracked motion).
struct PoseSequence {
  double fps = 30.0;
  /// Sequence frame of frames[0] (an artifact may cover part of a sequence; "first_frame"
  /// in the file, 0 when absent).
  int firstFrame = 0;
  std::vector<BodyPose> frames;
  std::string source;  ///< where it came from (file, clip), for manifests
  /// Rest (T-pose) joints of the body the poses move, at its shape ("rest_joints" in the
  /// file): a pose moves a body about its own joints, so a consumer given poses and a body
  /// checks they belong together (requirePosesMatchBody). Absent in older files.
  std::optional<std::array<Eigen::Vector3d, kJointCount>> restJoints;
};

}  // namespace simulcap
