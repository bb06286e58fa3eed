// Motions of the synthetic sequences (turn-around, procedural performance, blending,
// clip alignment) and the perturbed ground-truth body.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "body/BodyMesh.h"
#include "body/BodyModelIO.h"
#include "body/BodyPerturbation.h"
#include "body/DefaultBody.h"
#include "mesh/MeshChecks.h"
#include "body/Kinematics.h"
#include "body/Retarget.h"
#include "body/SynthMotion.h"

namespace simulcap {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

/// Angle (radians) of the rotation between two axis-angles.
double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Matrix3d d = axisAngleToMatrix(a).transpose() * axisAngleToMatrix(b);
  return std::acos(std::clamp(0.5 * (d.trace() - 1.0), -1.0, 1.0));
}

/// Angular velocity (radians per frame, parent axes) from frame i to i + 1 of joint k.
Eigen::Vector3d frameVelocity(const PoseSequence& s, int i, int k) {
  return matrixToAxisAngle(axisAngleToMatrix(s.frames[i + 1].rotations[k]) *
                           axisAngleToMatrix(s.frames[i].rotations[k]).transpose());
}

struct Smoothness {
  double maxStep = 0;        ///< largest per-frame joint rotation (radians)
  double maxStepChange = 0;  ///< largest change of a joint's angular velocity between frames
  double maxTranslationStep = 0, maxTranslationStepChange = 0;  ///< metres per frame
};

Smoothness smoothness(const PoseSequence& s, int from = 0, int to = -1) {
  if (to < 0) to = static_cast<int>(s.frames.size()) - 1;
  Smoothness m;
  for (int i = from; i < to; ++i) {
    for (int k = 0; k < kJointCount; ++k) {
      m.maxStep =
          std::max(m.maxStep, angleBetween(s.frames[i].rotations[k], s.frames[i + 1].rotations[k]));
      if (i + 1 < to)
        m.maxStepChange =
            std::max(m.maxStepChange, (frameVelocity(s, i + 1, k) - frameVelocity(s, i, k)).norm());
    }
    const Eigen::Vector3d v = s.frames[i + 1].translation - s.frames[i].translation;
    m.maxTranslationStep = std::max(m.maxTranslationStep, v.norm());
    if (i + 1 < to) {
      const Eigen::Vector3d w = s.frames[i + 2].translation - s.frames[i + 1].translation;
      m.maxTranslationStepChange = std::max(m.maxTranslationStepChange, (w - v).norm());
    }
  }
  return m;
}

bool samePose(const BodyPose& a, const BodyPose& b, double tol) {
  for (int k = 0; k < kJointCount; ++k)
    if ((a.rotations[k] - b.rotations[k]).norm() > tol) return false;
  return (a.translation - b.translation).norm() <= tol;
}

// ---------------------------------------------------------------------------------------
// Turn-around

TEST(Turnaround, Covers360DegreesMonotonicallyInPlace) {
  const PoseSequence s = turnaroundMotion();
  ASSERT_EQ(s.frames.size(), 151u);  // 5 s at 30 fps, both ends
  EXPECT_DOUBLE_EQ(s.fps, 30.0);
  const std::vector<double> yaw = rootYawPerFrame(s);
  EXPECT_NEAR(yaw.front(), 0.0, 1e-12);
  EXPECT_NEAR(yaw.back() - yaw.front(), 2 * kPi, 1e-9);
  double maxStep = 0;
  for (std::size_t i = 1; i < yaw.size(); ++i) {
    EXPECT_GT(yaw[i] - yaw[i - 1], 0.0) << "frame " << i;
    maxStep = std::max(maxStep, yaw[i] - yaw[i - 1]);
  }
  // Ease-in / ease-out: starts and ends at rest (zero angular velocity), a few degrees per
  // frame at the peak.
  EXPECT_LT(yaw[1] - yaw[0], 0.01 * maxStep);
  EXPECT_LT(yaw[yaw.size() - 1] - yaw[yaw.size() - 2], 0.01 * maxStep);
  EXPECT_LT(maxStep, 4.0 * kDeg);
  EXPECT_GT(maxStep, 2.4 * kDeg);
  // Root fixed, rotation a pure yaw; the A-pose with the legs apart at both ends; the sway
  // tiny but present.
  const BodyPose a = standingAPose(45.0, 14.0, defaultBodyGeneratorJoints());
  EXPECT_LT(a.translation.y(), -0.005);  // spread legs: the pelvis lower than in the T-pose
  double sway = 0;
  for (const BodyPose& p : s.frames) {
    EXPECT_EQ(p.translation, a.translation);
    EXPECT_EQ(p.rotations[kPelvis].x(), 0.0);
    EXPECT_EQ(p.rotations[kPelvis].z(), 0.0);
    EXPECT_LE(std::abs(p.rotations[kPelvis].y()), kPi + 1e-12);  // stored wrapped
    for (int k : {kLeftShoulder, kRightShoulder, kLeftHip, kRightHip, kLeftKnee, kLeftAnkle,
                  kRightAnkle})
      EXPECT_EQ(p.rotations[k], a.rotations[k]);
    for (int k : {kSpine1, kSpine2, kSpine3}) sway = std::max(sway, p.rotations[k].norm());
  }
  EXPECT_GT(sway, 0.05 * kDeg);
  EXPECT_LT(sway, 1.0 * kDeg);
  EXPECT_TRUE(samePose(s.frames.front(), a, 0.0));
  EXPECT_TRUE(samePose(s.frames.back(), a, 0.0));
}

TEST(Turnaround, StandsWithTheLegsApartAndTheSolesFlatOnTheFloor) {
  // On the mean default body and on two other shapes (the ground truth's rest joints).
  for (double height : {0.0, -1.0, 1.5}) {
    Eigen::VectorXd beta = Eigen::VectorXd::Zero(10);
    beta[0] = height, beta[7] = -0.5 * height;  // height, leg length
    const JointPositions rest = defaultBodyGeneratorJoints(beta);
    const double leg = (rest[kLeftAnkle] - rest[kLeftHip]).norm();
    for (double deg : {5.0, 9.0, 15.0}) {
      const BodyPose p = standingAPose(45.0, deg, rest);
      const JointTransforms g = forwardKinematics(rest, p);
      // The lower ankle keeps its rest height (a symmetric skeleton: both do).
      const double lowL = g[kLeftAnkle].translation().y() - rest[kLeftAnkle].y();
      const double lowR = g[kRightAnkle].translation().y() - rest[kRightAnkle].y();
      EXPECT_NEAR(std::min(lowL, lowR), 0.0, 1e-12) << deg;
      EXPECT_NEAR(std::max(lowL, lowR), 0.0, 1e-3) << deg;
      // The ankles moved apart by 2 L sin(deg) (straight legs), the feet kept their rest
      // orientation and the root only dropped.
      const double apart = g[kLeftAnkle].translation().x() - g[kRightAnkle].translation().x();
      const double restApart = rest[kLeftAnkle].x() - rest[kRightAnkle].x();
      EXPECT_NEAR(apart - restApart, 2.0 * leg * std::sin(deg * kDeg), 0.01 * leg) << deg;
      for (int k : {kLeftAnkle, kRightAnkle, kLeftFoot, kRightFoot})
        EXPECT_TRUE(g[k].linear().isApprox(Eigen::Matrix3d::Identity(), 1e-12)) << deg;
      EXPECT_EQ(p.translation.x(), 0.0);
      EXPECT_EQ(p.translation.z(), 0.0);
      // The drop is the left ankle's rise under the abduction (rotation about +z).
      const Eigen::Vector3d v = rest[kLeftAnkle] - rest[kLeftHip];
      const double rise = v.x() * std::sin(deg * kDeg) + v.y() * (std::cos(deg * kDeg) - 1.0);
      EXPECT_NEAR(-p.translation.y(), rise, 1e-3) << deg;
      EXPECT_GT(rise, 0.5 * leg * (1 - std::cos(deg * kDeg))) << deg;
    }
    EXPECT_TRUE(samePose(standingAPose(45.0, 0.0, rest), aPose(45.0), 0.0));
  }
  EXPECT_THROW(standingAPose(45.0, -1.0, defaultBodyGeneratorJoints()), std::invalid_argument);
  EXPECT_THROW(standingAPose(45.0, 31.0, defaultBodyGeneratorJoints()), std::invalid_argument);
  // The turn-around uses it on the rest joints it is given.
  TurnaroundOptions o;
  o.legAbductionDegrees = 12.0;
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(10);
  beta[0] = 1.0;
  o.restJoints = defaultBodyGeneratorJoints(beta);
  const PoseSequence s = turnaroundMotion(o);
  EXPECT_TRUE(samePose(s.frames.front(), standingAPose(45.0, 12.0, *o.restJoints), 0.0));
  o.legAbductionDegrees = 0.0;
  EXPECT_TRUE(samePose(turnaroundMotion(o).frames.back(), aPose(45.0), 0.0));
  o.legAbductionDegrees = 40.0;
  EXPECT_THROW(turnaroundMotion(o), std::invalid_argument);
}

TEST(Turnaround, OptionsDurationDirectionAndChecks) {
  for (double seconds : {4.0, 6.0}) {
    TurnaroundOptions o;
    o.durationSeconds = seconds;
    o.turnDegrees = -360.0;
    o.swayDegrees = 0.0;
    const PoseSequence s = turnaroundMotion(o);
    EXPECT_EQ(s.frames.size(), static_cast<std::size_t>(seconds * 30 + 1));
    const std::vector<double> yaw = rootYawPerFrame(s);
    EXPECT_NEAR(yaw.back(), -2 * kPi, 1e-9);
    for (std::size_t i = 1; i < yaw.size(); ++i) EXPECT_LT(yaw[i], yaw[i - 1]);
    for (const BodyPose& p : s.frames) EXPECT_EQ(p.rotations[kSpine2], Eigen::Vector3d::Zero());
  }
  TurnaroundOptions bad;
  bad.easeFraction = 0.6;
  EXPECT_THROW(turnaroundMotion(bad), std::invalid_argument);
  bad = {};
  bad.fps = 0;
  EXPECT_THROW(turnaroundMotion(bad), std::invalid_argument);
}

TEST(RootYaw, MatchesHeadingOfYawRotations) {
  for (double deg : {0.0, 30.0, -100.0, 179.0}) {
    BodyPose p;
    p.rotations[kPelvis] = Eigen::Vector3d(0, deg * kDeg, 0);
    EXPECT_NEAR(rootYaw(p), deg * kDeg, 1e-12);
    // A forward tilt does not change the heading.
    p.rotations[kPelvis] = matrixToAxisAngle(
        Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix() *
        Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()).toRotationMatrix());
    EXPECT_NEAR(rootYaw(p), deg * kDeg, 1e-9);
  }
}

// ---------------------------------------------------------------------------------------
// Procedural performance

TEST(ProceduralPerformance, StartsAndEndsInTheAPose) {
  const PoseSequence s = proceduralPerformance();
  ASSERT_EQ(s.frames.size(), 301u);  // 10 s at 30 fps
  EXPECT_TRUE(samePose(s.frames.front(), aPose(45.0), 0.0));
  EXPECT_TRUE(samePose(s.frames.back(), aPose(45.0), 0.0));
  // ... and it moves in between.
  double most = 0;
  for (const BodyPose& p : s.frames)
    for (int k = 0; k < kJointCount; ++k)
      most = std::max(most, angleBetween(p.rotations[k], aPose(45.0).rotations[k]));
  EXPECT_GT(most, 40 * kDeg);
}

TEST(ProceduralPerformance, IsC1SmoothForSeveralSeeds) {
  for (std::uint32_t seed : {0u, 1u, 2u, 3u, 4u, 5u}) {
    PerformanceOptions o;
    o.seed = seed;
    // At 30 fps: no joint faster than 360 degrees/s, the root slower than 1 m/s.
    const Smoothness m = smoothness(proceduralPerformance(o));
    EXPECT_LT(m.maxStep, 12.0 * kDeg) << "seed " << seed;
    EXPECT_LT(m.maxTranslationStep, 1.0 / 30) << "seed " << seed;
    // C1: sampled 4x finer, the per-frame change of every joint's angular velocity (and
    // of the root velocity) shrinks like 1 / fps^2 for a C1 motion but only like 1 / fps at
    // a velocity jump (a jump at 300 degrees/s would be 2.5 degrees per frame at 120 fps).
    o.fps = 120;
    const Smoothness fine = smoothness(proceduralPerformance(o));
    EXPECT_LT(fine.maxStepChange, 0.5 * kDeg) << "seed " << seed;
    EXPECT_LT(fine.maxTranslationStepChange, 0.001) << "seed " << seed;
    std::printf(
        "seed %u: max joint speed %.0f deg/s, max velocity change %.3f deg/frame at "
        "120 fps; root %.2f m/s, %.3f mm/frame change at 120 fps\n",
        seed, 30 * m.maxStep / kDeg, fine.maxStepChange / kDeg, 30 * m.maxTranslationStep,
        1e3 * fine.maxTranslationStepChange);
  }
}

TEST(ProceduralPerformance, StaysNearTheOriginWithFeetOnTheFloor) {
  const JointPositions rest = defaultBodyGeneratorJoints();
  for (std::uint32_t seed : {0u, 1u, 2u, 3u}) {
    PerformanceOptions o;
    o.seed = seed;
    const PoseSequence s = proceduralPerformance(o);
    double farthest = 0, lowest = 0, highest = 0, root = 0;
    for (const BodyPose& p : s.frames) {
      root = std::max(root, std::hypot(p.translation.x(), p.translation.z()));
      const JointPositions j = posedJoints(rest, p);
      for (int k : {kPelvis, kLeftAnkle, kRightAnkle, kHead})
        farthest = std::max(farthest, std::hypot(j[k].x(), j[k].z()));
      for (int k : {kLeftAnkle, kRightAnkle}) {
        lowest = std::min(lowest, j[k].y() - rest[k].y());
        highest = std::max(highest, j[k].y() - rest[k].y());
      }
      // Knees flex one way (positive x), at most ~80 degrees; elbows one way.
      for (int k : {kLeftKnee, kRightKnee}) {
        EXPECT_GE(p.rotations[k].x(), -1e-9);
        EXPECT_LT(p.rotations[k].norm(), 80 * kDeg);
      }
      EXPECT_LE(p.rotations[kLeftElbow].y(), 1e-9);
      EXPECT_GE(p.rotations[kRightElbow].y(), -1e-9);
      EXPECT_LT(p.rotations[kLeftElbow].norm(), 30 * kDeg);
    }
    EXPECT_LT(farthest, 0.5) << "seed " << seed;
    EXPECT_LT(root, 0.2) << "seed " << seed;
    EXPECT_GT(lowest, -0.003) << "seed " << seed;  // no ankle sinks into the floor
    EXPECT_GT(highest, 0.05) << "seed " << seed;   // but feet do get lifted (steps)
    std::printf(
        "seed %u: root within %.3f m, joints within %.3f m, ankles %.1f .. %.1f mm about "
        "rest height\n",
        seed, root, farthest, 1e3 * lowest, 1e3 * highest);
  }
}

TEST(ProceduralPerformance, StandingFootStaysPlanted) {
  // The step forward and back keeps the standing (right or left) foot in place while the
  // other one travels ~25 cm and comes back.
  const JointPositions rest = defaultBodyGeneratorJoints();
  PerformanceOptions o;
  o.segments = {PerformanceSegment::kStepForwardBack};
  o.durationSeconds = 2.2;
  o.amplitudeJitter = 0;
  for (std::uint32_t seed : {0u, 1u, 2u, 3u}) {
    o.seed = seed;
    const PoseSequence s = proceduralPerformance(o);
    double slideL = 0, slideR = 0, reachL = 0, reachR = 0;
    for (const BodyPose& p : s.frames) {
      const JointPositions j = posedJoints(rest, p);
      slideL = std::max(slideL, (j[kLeftAnkle] - rest[kLeftAnkle]).norm());
      slideR = std::max(slideR, (j[kRightAnkle] - rest[kRightAnkle]).norm());
      reachL = std::max(reachL, j[kLeftAnkle].z() - rest[kLeftAnkle].z());
      reachR = std::max(reachR, j[kRightAnkle].z() - rest[kRightAnkle].z());
    }
    const double planted = std::min(slideL, slideR), reach = std::max(reachL, reachR);
    EXPECT_LT(planted, 1e-4) << "seed " << seed;
    std::printf("seed %u: standing ankle moves %.4f mm, the stepping one reaches %.1f mm\n", seed,
                1e3 * planted, 1e3 * reach);
    EXPECT_NEAR(reach, 0.25, 0.005) << "seed " << seed;
  }
}

TEST(ProceduralPerformance, DeterministicPerSeedAndDifferentBetweenSeeds) {
  PerformanceOptions o;
  o.seed = 11;
  const PoseSequence a = proceduralPerformance(o), b = proceduralPerformance(o);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t i = 0; i < a.frames.size(); ++i)
    ASSERT_EQ(a.frames[i].toVector(), b.frames[i].toVector()) << "frame " << i;
  o.seed = 12;
  const PoseSequence c = proceduralPerformance(o);
  ASSERT_EQ(c.frames.size(), a.frames.size());
  double differ = 0;
  for (std::size_t i = 0; i < a.frames.size(); ++i)
    for (int k = 0; k < kJointCount; ++k)
      differ = std::max(differ, angleBetween(a.frames[i].rotations[k], c.frames[i].rotations[k]));
  EXPECT_GT(differ, 10 * kDeg);
}

TEST(ProceduralPerformance, LongerDurationsRepeatTheProgram) {
  PerformanceOptions o;
  o.durationSeconds = 25;
  o.fps = 25;
  const PoseSequence s = proceduralPerformance(o);
  EXPECT_EQ(s.frames.size(), 626u);
  EXPECT_TRUE(samePose(s.frames.back(), aPose(45.0), 0.0));
  EXPECT_LT(25 * smoothness(s).maxStep, 360.0 * kDeg);
  EXPECT_EQ(performanceSegmentFromName("knee_bend"), PerformanceSegment::kKneeBend);
  EXPECT_FALSE(performanceSegmentFromName("jump").has_value());
  o.amplitudeJitter = 0.7;
  EXPECT_THROW(proceduralPerformance(o), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------
// Joining a turn-around and a performance or a CMU clip

PoseSequence cmuWalk() {
  RetargetOptions options;
  options.targetFps = 30;
  options.restFloorY = 0.0;  // the default body's soles are on y = 0
  return importBvh(std::filesystem::path(SIMULCAP_CMU_DIR) / "02_01.bvh",
                   defaultBodyGeneratorJoints(), options);
}

TEST(AlignClipStart, CmuClipStartsAtTheOriginFacingPlusZ) {
  const PoseSequence clip = cmuWalk();
  ASSERT_GT(clip.frames.size(), 30u);
  // Not there already (else the test would prove nothing).
  const Eigen::Vector3d t0 = clip.frames[0].translation;
  EXPECT_GT(std::hypot(t0.x(), t0.z()) + std::abs(rootYaw(clip.frames[0])), 0.1);
  const PoseSequence a = alignClipStart(clip);
  ASSERT_EQ(a.frames.size(), clip.frames.size());
  EXPECT_NEAR(a.frames[0].translation.x(), 0.0, 1e-12);
  EXPECT_NEAR(a.frames[0].translation.z(), 0.0, 1e-12);
  EXPECT_NEAR(rootYaw(a.frames[0]), 0.0, 1e-9);
  // A rigid motion about the vertical: heights, distances, yaw changes and the joint
  // rotations below the root are unchanged.
  const std::vector<double> y0 = rootYawPerFrame(clip), y1 = rootYawPerFrame(a);
  for (std::size_t i = 0; i < clip.frames.size(); ++i) {
    const BodyPose &p = clip.frames[i], &q = a.frames[i];
    EXPECT_NEAR(q.translation.y(), p.translation.y(), 1e-12);
    EXPECT_NEAR((q.translation - a.frames[0].translation).norm(),
                (p.translation - clip.frames[0].translation).norm(), 1e-9);
    EXPECT_NEAR(y1[i] - y1[0], y0[i] - y0[0], 1e-9);
    for (int k = 1; k < kJointCount; ++k) EXPECT_EQ(q.rotations[k], p.rotations[k]);
  }
  // The walk goes forwards (+z) after the alignment.
  const Eigen::Vector3d end = a.frames.back().translation;
  EXPECT_GT(end.z(), 1.0);
  EXPECT_LT(std::abs(end.x()), 0.5 * end.z());

  ClipStart target;
  target.x = 0.3, target.z = -0.2, target.yawDegrees = 90, target.headingFrames = 10;
  const PoseSequence b = alignClipStart(clip, target);
  EXPECT_NEAR(b.frames[0].translation.x(), 0.3, 1e-12);
  EXPECT_NEAR(b.frames[0].translation.z(), -0.2, 1e-12);
  double s = 0, c = 0;
  for (int i = 0; i < 10; ++i)
    s += std::sin(rootYaw(b.frames[i])), c += std::cos(rootYaw(b.frames[i]));
  EXPECT_NEAR(std::atan2(s, c), 90 * kDeg, 1e-9);
}

TEST(BlendSequences, NoJumpAtTheJunction) {
  const PoseSequence turn = turnaroundMotion();
  const PoseSequence walk = alignClipStart(cmuWalk());
  const int na = static_cast<int>(turn.frames.size());
  const int blend = 15;
  const PoseSequence joined = blendSequences(turn, walk, blend);
  ASSERT_EQ(joined.frames.size(), turn.frames.size() + blend + walk.frames.size());
  EXPECT_TRUE(samePose(joined.frames[na - 1], turn.frames.back(), 0.0));
  EXPECT_TRUE(samePose(joined.frames[na + blend], walk.frames.front(), 0.0));
  EXPECT_NE(joined.source.find("02_01"), std::string::npos);
  const Smoothness junction = smoothness(joined, na - 1, na + blend);
  const Smoothness inside = smoothness(walk, 0, 30);
  // The blend moves no joint faster than ~6 degrees or the root more than 1 cm per frame.
  EXPECT_LT(junction.maxStep, 6 * kDeg);
  EXPECT_LT(junction.maxTranslationStep, 0.01);
  std::printf("junction: %.2f deg/frame (walk itself %.2f), root %.1f mm/frame\n",
              junction.maxStep / kDeg, inside.maxStep / kDeg, 1e3 * junction.maxTranslationStep);
  // Without the blend there is a jump (the check above can fail).
  const PoseSequence hard = blendSequences(turn, walk, 0);
  EXPECT_GT(smoothness(hard, na - 1, na).maxStep, 10 * kDeg);

  // Turn-around into the procedural performance: both at rest in the A-pose there, so
  // the whole sequence stays C1.
  const PoseSequence perf = proceduralPerformance();
  const PoseSequence full = blendSequences(turn, perf, 5);
  EXPECT_EQ(full.frames.size(), turn.frames.size() + 5 + perf.frames.size());
  TurnaroundOptions to;
  to.fps = 120;
  PerformanceOptions po;
  po.fps = 120;
  const PoseSequence fine = blendSequences(turnaroundMotion(to), proceduralPerformance(po), 20);
  EXPECT_LT(smoothness(fine).maxStepChange, 0.5 * kDeg);

  PoseSequence other = perf;
  other.fps = 25;
  EXPECT_THROW(blendSequences(turn, other, 3), std::invalid_argument);
  EXPECT_THROW(blendSequences(turn, perf, -1), std::invalid_argument);
}

TEST(BlendSequences, KeepsTheFeetOnTheFloorBetweenTwoStances) {
  // The turn-around's open stance (legs 10 degrees apart, pelvis lowered) into the
  // performance's plain A-pose: with the rest joints the lower ankle stays at its rest
  // height in every blended frame; interpolated naively, the feet sink by millimetres.
  const JointPositions rest = defaultBodyGeneratorJoints();
  TurnaroundOptions to;
  to.legAbductionDegrees = 10.0;
  const PoseSequence turn = turnaroundMotion(to);
  const PoseSequence perf = proceduralPerformance();
  auto lift = [&](const BodyPose& p) {
    const JointPositions j = posedJoints(rest, p);
    return std::min(j[kLeftAnkle].y() - rest[kLeftAnkle].y(),
                    j[kRightAnkle].y() - rest[kRightAnkle].y());
  };
  const int na = static_cast<int>(turn.frames.size()), blend = 15;
  const PoseSequence kept = blendSequences(turn, perf, blend, &rest);
  const PoseSequence naive = blendSequences(turn, perf, blend);
  double worstKept = 0, worstNaive = 0;
  for (int i = na - 1; i <= na + blend; ++i) {
    worstKept = std::max(worstKept, std::abs(lift(kept.frames[i])));
    worstNaive = std::max(worstNaive, std::abs(lift(naive.frames[i])));
    // Only the height changed.
    EXPECT_EQ(kept.frames[i].translation.x(), naive.frames[i].translation.x());
    EXPECT_EQ(kept.frames[i].rotations[kLeftHip], naive.frames[i].rotations[kLeftHip]);
  }
  std::printf("feet during the blend: %.2e m off the floor (naive slerp: %.2f mm)\n", worstKept,
              1e3 * worstNaive);
  EXPECT_LT(worstKept, 1e-9);
  EXPECT_GT(worstNaive, 1e-3);
  EXPECT_LT(smoothness(kept, na - 1, na + blend).maxTranslationStep, 0.01);
}

// ---------------------------------------------------------------------------------------
// Perturbed ground-truth body

const BodyModel& body() {
  static const BodyModel model = makeDefaultBody();
  return model;
}

std::vector<Vec3f> shaped(const BodyModel& m, const Eigen::VectorXd& beta) {
  std::vector<Vec3f> out(m.vertexCount());
  const Eigen::VectorXf b = beta.cast<float>();
  for (int i = 0; i < m.vertexCount(); ++i)
    out[i] = m.templateVertices[i] + m.shapeDirs.middleRows(3 * i, 3) * b;
  return out;
}

Eigen::VectorXd randomBeta(int count, unsigned seed) {
  Eigen::VectorXd b(count);
  for (int c = 0; c < count; ++c) b[c] = std::sin(12.9898 * (c + 1) + 78.233 * seed) * 1.2;
  return b;
}

TEST(PerturbBody, SmallSmoothDisplacementsValidAndFreeOfSelfIntersections) {
  const BodyModel& m = body();
  for (unsigned seed : {1u, 2u}) {
    const Eigen::VectorXd beta = seed == 1 ? Eigen::VectorXd() : randomBeta(m.shapeCount(), seed);
    BodyPerturbationInfo info;
    const BodyModel p = perturbBody(m, beta, {}, seed, &info);
    EXPECT_EQ(validateBodyModel(p), "");
    ASSERT_EQ(p.vertexCount(), m.vertexCount());
    EXPECT_EQ(p.faces, m.faces);
    EXPECT_EQ(p.skinJoints, m.skinJoints);
    EXPECT_EQ(p.skinWeights, m.skinWeights);
    EXPECT_EQ(p.partLabels, m.partLabels);
    EXPECT_EQ(p.shapeDirs.rows(), m.shapeDirs.rows());
    EXPECT_EQ(p.shapeDirs.cols(), m.shapeDirs.cols());
    EXPECT_EQ(p.shapeDirs.cwiseAbs().maxCoeff(), 0.0f);
    const std::vector<Vec3f> base =
        shaped(m, beta.size() ? beta : Eigen::VectorXd::Zero(m.shapeCount()));
    double sum = 0, most = 0, baseFloor = 1e9, floor = 1e9;
    for (int i = 0; i < m.vertexCount(); ++i) {
      const double d = (p.templateVertices[i] - base[i]).cast<double>().norm();
      sum += d * d, most = std::max(most, d);
      baseFloor = std::min(baseFloor, double(base[i].y()));
      floor = std::min(floor, double(p.templateVertices[i].y()));
    }
    const double rms = std::sqrt(sum / m.vertexCount());
    EXPECT_GE(rms, 0.004);
    EXPECT_LE(rms, 0.016);
    EXPECT_LT(most, 0.02);
    EXPECT_NEAR(floor, baseFloor, 0.002);  // soles stay on the floor
    EXPECT_FALSE(meshSelfIntersects(p.templateVertices, p.faces)) << "seed " << seed;
    std::printf(
        "seed %u: total RMS %.2f mm, max %.2f mm; surface RMS %.2f mm (area %.2f), max "
        "%.2f mm; proportions RMS %.2f mm, max %.2f mm; floor %+.2f mm\n",
        seed, 1e3 * rms, 1e3 * most, 1e3 * info.surfaceRms, 1e3 * info.surfaceRmsArea,
        1e3 * info.surfaceMax, 1e3 * info.proportionRms, 1e3 * info.proportionMax,
        1e3 * (floor - baseFloor));
    EXPECT_NEAR(info.totalRms, rms, 1e-6);
    // Joints are regressed from the new template: they move, a little.
    double jointMove = 0;
    for (int k = 0; k < kJointCount; ++k) {
      Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
      for (const auto& [i, w] : m.jointRegressor[k]) {
        a += double(w) * base[i].cast<double>();
        b += double(w) * p.templateVertices[i].cast<double>();
      }
      jointMove = std::max(jointMove, (a - b).norm());
    }
    EXPECT_GT(jointMove, 0.002);
    EXPECT_LT(jointMove, 0.02);
  }
}

TEST(PerturbBody, IsOutsideTheShapeSpace) {
  const BodyModel& m = body();
  const Eigen::VectorXd beta = randomBeta(m.shapeCount(), 5);
  const std::vector<Vec3f> member = shaped(m, beta);
  Eigen::VectorXd fitted;
  EXPECT_LT(shapeSpaceResidual(m, member, false, &fitted), 1e-4);
  EXPECT_LT((fitted - beta).cwiseAbs().maxCoeff(), 1e-3);
  const BodyModel p = perturbBody(m, beta, {}, 5);
  const double residual = shapeSpaceResidual(m, p.templateVertices);
  const double withTranslation = shapeSpaceResidual(m, p.templateVertices, true);
  EXPECT_GE(residual, 0.004);
  EXPECT_GE(withTranslation, 0.004);
  // The proportions alone are off the shape basis too.
  BodyPerturbationOptions onlyProportions;
  onlyProportions.surfaceRms = 0;
  const double proportions =
      shapeSpaceResidual(m, perturbBody(m, beta, onlyProportions, 5).templateVertices);
  EXPECT_GT(proportions, 0.001);
  std::printf(
      "shape-space residual: member %.2e m; perturbed %.2f mm (with translation %.2f "
      "mm); proportions alone %.2f mm\n",
      shapeSpaceResidual(m, member), 1e3 * residual, 1e3 * withTranslation, 1e3 * proportions);
  EXPECT_THROW(shapeSpaceResidual(m, std::vector<Vec3f>(3)), std::invalid_argument);
}

TEST(PerturbBody, DeterministicPerSeed) {
  const BodyModel& m = body();
  const BodyModel a = perturbBody(m, {}, {}, 9), b = perturbBody(m, {}, {}, 9);
  EXPECT_EQ(a.templateVertices, b.templateVertices);
  EXPECT_EQ(a.name, "simulcap-default-perturbed-9");
  const BodyModel c = perturbBody(m, {}, {}, 10);
  double differ = 0;
  for (int i = 0; i < m.vertexCount(); ++i)
    differ = std::max(differ, double((a.templateVertices[i] - c.templateVertices[i]).norm()));
  EXPECT_GT(differ, 0.005);
  EXPECT_THROW(perturbBody(m, Eigen::VectorXd::Zero(3), {}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace simulcap
