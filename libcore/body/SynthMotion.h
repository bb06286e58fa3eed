#pragma once
/// @file SynthMotion.h
/// @brief Motions of the synthetic RGBD sequences (the project's ground truth): the
/// turn-around in the A-pose that starts every capture (paper Sec. 3: the subject turns
/// once in front of the camera for the avatar), a built-in procedural performance that
/// needs no external file (Sec. 4: the tracked part), and the glue to join them or a
/// retargeted motion-capture clip (importBvh) into one sequence.
///
/// Conventions (Skeleton.h): body frame y up, the default body stands at the origin facing
/// +z with its soles on y = 0; pose translation 0 with straight legs stands it on the
/// floor. Yaw is the heading about +y: a root rotation of yaw psi turns the facing
/// direction +z into (sin psi, 0, cos psi) (positive = counter-clockwise seen from above).
/// Every function is deterministic (no global state; the procedural performance uses its
/// own seeded generator, not <random>'s distributions, so results do not depend on the
/// standard library).

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "body/Kinematics.h"
#include "body/Skeleton.h"

namespace simulcap {

/// @brief Options of turnaroundMotion.
struct TurnaroundOptions {
  /// Length of the turn in seconds (the paper's subjects take about 4-6 s). > 0.
  double durationSeconds = 5.0;
  /// Frame rate (Hz). The sequence has round(durationSeconds * fps) + 1 frames at i / fps,
  /// the last one at the end of the turn.
  double fps = 30.0;
  /// Total turn in degrees, signed (+: counter-clockwise seen from above, i.e. about +y).
  double turnDegrees = 360.0;
  /// Arms lowered from the T-pose by this much (aPose() of BodyMesh.h).
  double aPoseDegrees = 45.0;
  /// Legs spread sideways by this much at each hip (abduction), in [0, 30]: the paper's
  /// subjects turn in an A-pose with open legs, which keeps the legs (and trouser legs)
  /// apart in the fused surface; see standingAPose. 0 = the legs of aPose().
  double legAbductionDegrees = 14.0;
  /// Rest (T-pose) joints of the body the motion is for (the root drop that keeps the
  /// spread feet on the floor is solved on them); unset = defaultBodyGeneratorJoints().
  std::optional<JointPositions> restJoints;
  /// Fraction of the duration spent speeding up, and again slowing down, in (0, 0.5]:
  /// the yaw rate rises as a raised cosine from 0 to its peak, stays constant, and falls
  /// back to 0 (C2 yaw, zero angular velocity at both ends). 0.5 = one bell-shaped pulse.
  double easeFraction = 0.25;
  /// Amplitude (degrees) of a slow natural sway of the spine (sideways and forwards, split
  /// over spine1..spine3), faded in and out so the ends are exactly the A-pose; 0 = rigid.
  /// It never moves the root.
  double swayDegrees = 1.0;
  /// Period of the sway (seconds).
  double swayPeriodSeconds = 2.5;
};

/// @brief The stance of the turn-around: aPose(armDegrees) with both hips abducted by
/// @p legDegrees (left leg about +z, right about -z: the feet move apart by about
/// 2 L sin(legDegrees), L the leg length), each ankle rolled back by the same angle so that
/// the feet keep their rest orientation (soles flat), and the root translation lowered
/// (only vertically) so that the lower of the two ankles keeps its rest height on @p rest
/// (the other, on a left-right asymmetric skeleton, is higher by the asymmetry). legDegrees
/// = 0 gives aPose(armDegrees) exactly. Throws std::invalid_argument outside [0, 30].
BodyPose standingAPose(double armDegrees, double legDegrees, const JointPositions& rest);

/// @brief A 360-degree turn in place about the vertical in the A-pose: root translation
/// constant (that of standingAPose: the spread feet on the floor), root rotation a pure
/// yaw following an ease-in/ease-out profile; first and last frames are exactly
/// standingAPose(aPoseDegrees, legAbductionDegrees, rest) (a full turn ends at yaw 0 mod
/// 360; root rotations are stored wrapped to (-180, 180] degrees, rootYawPerFrame unwraps
/// them). Throws std::invalid_argument for a non-positive duration or fps, an easeFraction
/// outside (0, 0.5] or a leg abduction outside [0, 30] degrees.
PoseSequence turnaroundMotion(const TurnaroundOptions& options = {});

/// @brief The segments of the procedural performance (each starts and ends in the A-pose).
enum class PerformanceSegment {
  kFrontArmRaise,    ///< both arms forward to about horizontal, elbows slightly bent
  kSideArmRaise,     ///< both arms sideways to slightly above horizontal
  kTorsoTwist,       ///< spine twisted one way then the other (feet planted)
  kForwardBend,      ///< hips and spine flexed, arms hanging, feet planted
  kStepsInPlace,     ///< weight shift, lift one foot, put it down; then the other
  kStepForwardBack,  ///< weight shift, one foot steps forward, stand split, steps back
  kKneeBend,         ///< a shallow squat (knees about 65 degrees), arms forward
  kCount
};

/// @brief "front_arm_raise", "side_arm_raise", "torso_twist", "forward_bend",
/// "steps_in_place", "step_forward_back", "knee_bend".
const char* performanceSegmentName(PerformanceSegment segment);
/// @brief The segment of a name of performanceSegmentName; nullopt if unknown.
std::optional<PerformanceSegment> performanceSegmentFromName(const std::string& name);
/// @brief All segments in their nominal order.
std::vector<PerformanceSegment> allPerformanceSegments();

/// @brief Options of proceduralPerformance.
struct PerformanceOptions {
  /// Total length in seconds. The segments' nominal timing adds up to 13.3 s; the
  /// program is repeated round(duration / nominal) times (at least once, re-drawn per
  /// round) and its timing scaled uniformly to the requested duration. > 0.
  double durationSeconds = 10.0;
  /// Frame rate (Hz); round(durationSeconds * fps) + 1 frames at i / fps.
  double fps = 30.0;
  /// Seed of the per-segment draws: amplitude factor, which side goes first (mirroring)
  /// and, with shuffleSegments, the order. Same seed -> identical sequence.
  std::uint32_t seed = 0;
  /// Arms of the A-pose the performance starts and ends in (and returns to between
  /// segments); match TurnaroundOptions::aPoseDegrees.
  double aPoseDegrees = 45.0;
  /// Each segment's amplitudes (angles, step length) are multiplied by a factor drawn
  /// uniformly in [1 - jitter, 1 + jitter]; in [0, 0.5].
  double amplitudeJitter = 0.15;
  /// Shuffle the segments' order per round (seeded); false: the order of @ref segments.
  bool shuffleSegments = true;
  /// Choose per segment (seeded) whether it starts with the left or the right side.
  bool randomSide = true;
  /// Length of the step of kStepForwardBack (ankle to ankle, metres, before jitter).
  double stepLength = 0.25;
  /// Which segments, in nominal order (empty = all).
  std::vector<PerformanceSegment> segments;
  /// Rest (T-pose) joints of the body the motion is for: the root translation is solved
  /// per frame so that the standing feet stay planted (ankles at their rest place and
  /// height) on this skeleton; unset = defaultBodyGeneratorJoints() (the mean default
  /// body). On another skeleton the feet slide by about the difference in leg geometry.
  std::optional<JointPositions> restJoints;
};

/// @brief A built-in performance of segments (PerformanceSegment), each a chain of key
/// poses joined by smoothstep interpolation (per-joint quaternion slerp with weight
/// 3u^2 - 2u^3: C1, zero velocity at every key), starting and ending in
/// aPose(aPoseDegrees) with root translation 0 and returning to it between segments.
/// Joint angles stay anatomically plausible (at the largest jitter: knees flex one way
/// only, at most 75 degrees; hips at most 60 degrees of flexion; elbows flex one way, at
/// most 17 degrees; spine at most 35 degrees of flexion above a 23-degree pelvis tilt, or
/// 41 degrees of twist; arms at most 20 degrees above horizontal). The root translation is
/// solved per frame so that the standing foot (both feet while both stand) stays planted
/// and flat on restJoints (exact on a left-right symmetric skeleton: the weight shifts
/// and the split stance are solved as closed linkages); the root stays within about
/// 0.15 m of the origin horizontally. At the defaults the fastest joint moves at about
/// 300 degrees/s. Throws std::invalid_argument for bad options.
PoseSequence proceduralPerformance(const PerformanceOptions& options = {});

/// @brief @p a, then @p blendFrames frames that take a's last pose to b's first
/// (per-joint quaternion slerp and linear root translation, both with a smoothstep
/// weight k / (blendFrames + 1) eased, so a junction between poses at rest is C1), then
/// @p b. blendFrames = 0 is plain concatenation. The fps must agree (within 1e-9); the
/// result's source is "a.source + b.source". Throws std::invalid_argument if the rates
/// differ, blendFrames < 0, or either sequence is empty.
///
/// With @p restJoints (the skeleton the poses are for), each blended frame's root is also
/// moved vertically so that the lower ankle's height above its rest height goes linearly
/// (with the same weight) from its value in a's last frame to that in b's first: between
/// two stances the feet neither sink into the floor nor float (interpolating joint angles
/// and the root translation independently does not keep a foot's height).
PoseSequence blendSequences(const PoseSequence& a, const PoseSequence& b, int blendFrames,
                            const JointPositions* restJoints = nullptr);

/// @brief Where alignClipStart puts a clip's first frame.
struct ClipStart {
  double x = 0.0, z = 0.0;  ///< root translation of the first frame, horizontally (metres)
  double yawDegrees = 0.0;  ///< heading of the first frame (0 = facing +z)
  /// The heading to align is the circular mean of the root yaw over this many first
  /// frames (1 = the first frame only; more smooths a walking clip's pelvis swing).
  int headingFrames = 1;
};

/// @brief The clip moved rigidly about the vertical (a rotation about +y and a horizontal
/// shift, the same for every frame) so that its first frame's root translation is at
/// (target.x, *, target.z) and its heading is target.yawDegrees; heights are unchanged
/// (importBvh's floor levelling stays valid). With the default target the performance
/// begins where turnaroundMotion ended: at the origin facing +z.
PoseSequence alignClipStart(const PoseSequence& clip, const ClipStart& target = {});

/// @brief Heading of a pose's root rotation R in (-pi, pi] radians: atan2 of the
/// horizontal part of R (0, 0, 1) (R's left axis if the forward axis is vertical).
double rootYaw(const BodyPose& pose);
/// @brief rootYaw of every frame, unwrapped (successive values differ by less than pi),
/// the first in (-pi, pi] (radians).
std::vector<double> rootYawPerFrame(const PoseSequence& sequence);

}  // namespace simulcap
