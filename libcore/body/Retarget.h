#pragma once
/// @file Retarget.h
/// @brief Motion capture (BVH) onto the 24-joint SMPL-like body: name maps, unit scaling,
/// the synthetic T-pose first frame, resampling and per-joint rest-pose alignment.
///
/// Retargeting matches global joint orientations. With Q_b(t) the global rotation of the
/// BVH joint b mapped to SMPL joint k (re-expressed in the body frame by the axis change
/// C: Q = C G_b C^T) and A_k the rotation that takes the SMPL rest bone direction of k
/// (towards its chain child) to the BVH rest bone direction of b, the SMPL joint gets the
/// global orientation
///
///   P_k(t) = Q_b(t) A_k,  so the SMPL bone points where the BVH bone points,
///
/// and the pose stores the local rotations r_k = P_parent(k)^T P_k = A_p^T (Q_p^T Q_b) A_k:
/// the BVH rotation relative to its rest, conjugated by the alignment where parent and
/// child alignments agree, plus the rest-pose difference where they do not (e.g. a BVH
/// whose rest has the arms down). By default only the limb chains are aligned (see
/// RestAlignment); the pelvis, spine, neck, head and feet keep A = I (both rests stand
/// upright, feet flat, facing +z once C is applied). SMPL joints the map leaves out get a
/// share of the rotation between the nearest mapped ancestor and the next mapped joint
/// along their chain (slerp of the two global orientations: two missing spine joints
/// between mapped ones get a third each), or the parent's orientation (local identity) at
/// the end of a chain (the hands, i.e. fingers, for CMU).
///
/// The root trajectory is the BVH hip centre (midpoint of the joints mapped to the hips)
/// in metres, in the body frame, optionally scaled by the ratio of leg lengths (SMPL /
/// BVH) so that strides match the target's legs and the feet do not slide; the world
/// floor is y = 0 (BVH y = 0, or the feet's stance height when the rest floor is given).

#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include "body/Bvh.h"
#include "body/Kinematics.h"
#include "body/Skeleton.h"

namespace simulcap {

/// @brief Metres per CMU database unit: (1 / 0.45) * 2.54 / 100 (CMU FAQ).
inline constexpr double kCmuUnitMetres = (1.0 / 0.45) * 2.54 / 100.0;

/// @brief SMPL joint -> BVH joint name ("" = not in the BVH file).
struct BvhNameMap {
  std::string name;  ///< "cmu-motionbuilder", "cmu-3dsmax" or the user file
  std::array<std::string, kJointCount> bvhJoint;
  bool cmu = false;  ///< a CMU conversion (its unit is kCmuUnitMetres)
};

/// @brief CMU's MotionBuilder-friendly conversion (Hips, LeftUpLeg, LeftLeg, LeftFoot,
/// LeftToeBase, LowerBack, Spine, Spine1, Neck1, Head, LeftShoulder, LeftArm, LeftForeArm,
/// LeftFingerBase, ...); the SMPL hands (fingers) are left out.
BvhNameMap cmuMotionBuilderNameMap();

/// @brief CMU's 3ds Max-friendly conversion (Hips, LeftHip, LeftKnee, LeftAnkle, LeftToe,
/// lowerback, Chest, Chest2, Neck, Head, LeftCollar, LeftShoulder, LeftElbow, lhand, ...).
BvhNameMap cmu3dsMaxNameMap();

/// @brief Index of the BVH joint called @p name (exact, else a unique case-insensitive
/// match), or -1.
int resolveBvhJoint(const BvhMotion& motion, const std::string& name);

/// @brief True when every joint named by @p map exists in @p motion; else lists the
/// missing names in @p missing.
bool nameMapFits(const BvhNameMap& map, const BvhMotion& motion, std::string* missing = nullptr);

/// @brief The built-in map (MotionBuilder- or 3ds Max-friendly CMU) that fits @p motion.
/// Throws InputError naming the BVH file and the missing joints when neither fits.
BvhNameMap detectNameMap(const BvhMotion& motion);

/// @brief Reads a user map, a JSON object {"smpl_joint": "bvh_joint", ...} (SMPL names as
/// in kJointNames; missing keys, null or "" = not in the BVH). The pelvis is required.
/// Throws InputError naming the file for unknown SMPL names or non-string values.
BvhNameMap readNameMap(const std::filesystem::path& path);

/// @brief What to do with the first frame (many CMU conversions start with a synthetic
/// T-pose that is not part of the motion).
enum class FirstFrame { kAuto, kSkip, kKeep };

/// @brief True when frame 0 is a synthetic pose: all rotation channels zero while frame 1
/// differs, or a jump to frame 1 (largest joint rotation change over 10 degrees and over
/// 4 times the largest change among the next five frame pairs).
bool hasSyntheticFirstFrame(const BvhMotion& motion);

/// @brief Which joints get the rest-pose alignment A_k (the others keep A_k = I).
enum class RestAlignment {
  /// The leg and arm chains (hips, knees, collars, shoulders, elbows, wrists): there the
  /// rests differ as poses (CMU MotionBuilder rest: legs 20 degrees apart; 3ds Max rest:
  /// arms down; SMPL: T-pose, legs nearly vertical). The axial chain (pelvis, spine, neck,
  /// head) and the feet stand upright / flat in every rest, and their bone directions
  /// differ by where each skeleton puts its joints, not by pose: aligning SMPL's
  /// forward-leaning neck -> head bone with CMU's vertical one would tip the head back.
  kLimbs,
  kAllJoints,  ///< every mapped joint with a chain child except the pelvis
  kNone        ///< transfer the BVH global orientations unchanged
};

/// @brief Options of retargetBvh (the defaults suit the CMU clips).
struct RetargetOptions {
  /// Metres per BVH unit; <= 0: kCmuUnitMetres for the CMU maps, else the unit among
  /// metre, centimetre, millimetre, inch and the CMU unit that makes the rest skeleton's
  /// height closest to 1.7 m.
  double unitScale = 0.0;
  FirstFrame firstFrame = FirstFrame::kAuto;
  /// Output rate in Hz; <= 0 keeps the BVH rate (1 / Frame Time, snapped to an integer
  /// when within 0.01 %).
  double targetFps = 0.0;
  /// Scale the root trajectory by (SMPL leg length / BVH leg length), hip to knee to ankle.
  bool scaleRootByLegLength = true;
  /// Height (body frame y) of the floor under the rest joints, e.g. the lowest vertex of
  /// the body's rest template. When set, the motion is put on the floor y = 0 by its foot
  /// contacts: a foot (the lower of its ankle and foot joints) whose horizontal speed is
  /// under 0.2 m/s is a contact; a plane is fitted robustly to the contacts' clearances
  /// (height minus the joint's rest height above that floor) and the whole motion is
  /// rotated (levelFloor, at most 3 degrees) and shifted so that plane becomes y = 0:
  /// stance feet then stand at their rest height above the floor. Without enough contacts,
  /// the 10th percentile of the per-frame lowest clearance is put at 0. When unset, the
  /// BVH floor (BVH y = 0, scaled) is the world floor.
  std::optional<double> restFloorY;
  /// With restFloorY: also remove a small tilt of the capture floor (CMU 02_01 climbs
  /// about 4 cm over its 3 m walk); false: a vertical shift only.
  bool levelFloor = true;
  /// Rotation taking BVH axes to the body frame (x left, y up, z forward); unset: found
  /// from the rest skeleton (up = pelvis -> head, left = right hip -> left hip), snapped
  /// to the nearest signed axes (identity for CMU: y up, facing +z, +x = left).
  std::optional<Eigen::Matrix3d> bvhToBody;
  RestAlignment alignment = RestAlignment::kLimbs;
  /// Name map; unset: detectNameMap().
  std::optional<BvhNameMap> nameMap;
};

/// @brief What retargeting decided (for manifests and logs).
struct RetargetInfo {
  std::string nameMap;
  double unitScale = 1.0;
  double legScale = 1.0;
  bool skippedFirstFrame = false;
  double sourceFps = 0.0;
  int sourceFrames = 0;
  Eigen::Matrix3d bvhToBody = Eigen::Matrix3d::Identity();
  double floorOffset = 0.0;  ///< vertical shift at the contacts' centre (restFloorY, metres)
  double floorTilt = 0.0;    ///< tilt removed by levelFloor (degrees)
  int floorContacts = 0;     ///< foot contacts the floor plane was fitted to
};

/// @brief Retargets @p motion onto the body whose rest (T-pose) joints are @p restJoints
/// (body frame, metres). Throws InputError naming the BVH file when the name map refers
/// to missing joints or no frame is left.
PoseSequence retargetBvh(const BvhMotion& motion, const JointPositions& restJoints,
                         const RetargetOptions& options = {}, RetargetInfo* info = nullptr);

/// @brief readBvh + retargetBvh; the sequence's source is the file path.
PoseSequence importBvh(const std::filesystem::path& path, const JointPositions& restJoints,
                       const RetargetOptions& options = {}, RetargetInfo* info = nullptr);

/// @brief Resamples @p poses to @p fps over the same time span (frames at i / fps from the
/// first frame, floor(duration * fps) + 1 of them): joint rotations by quaternion slerp,
/// the root translation linearly. An integer rate ratio (120 -> 30 Hz) picks every n-th
/// frame exactly.
PoseSequence resamplePoseSequence(const PoseSequence& poses, double fps);

}  // namespace simulcap
