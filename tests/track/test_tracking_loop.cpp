// The per-frame loop (TrackingLoop.h) on a rendered bare body performing (the built-in
// procedural performance, Kinect noise): every frame tracked from the prediction, and a
// sudden jump detected from the energies and recovered.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>

#include "BodyAndPrior.h"
#include "PoseError.h"
#include "RenderedBody.h"
#include "TempDir.h"
#include "base/Error.h"
#include "base/Files.h"
#include "body/BodyModelIO.h"
#include "body/Kinematics.h"
#include "body/SynthMotion.h"
#include "track/TrackingLoop.h"

namespace simulcap {
namespace {

class TrackingLoopOnRenders : public test::BodyAndPriorTest {};

DepthObservation observe(const BodyModel& model, const BodyPose& pose, unsigned seed) {
  const Eigen::Matrix4d T = test::frontCamera();
  const cv::Mat depth = test::renderBodyDepth(model, pose, Eigen::VectorXd(), T, true, seed);
  return makeDepthObservation(depth, cv::Mat(), test::kinectCamera(), T, DepthParams{});
}

TEST_F(TrackingLoopOnRenders, TracksAPerformanceFrameByFrame) {
  const JointPositions rest = bodyRestJoints(model());
  PerformanceOptions o;
  o.durationSeconds = 13.3;  // the nominal timing; the first 3 s are tracked
  o.seed = 5;
  o.restJoints = rest;
  const PoseSequence motion = proceduralPerformance(o);
  BodyTracker tracker(model(), Eigen::VectorXd(), &prior(), BodyTrackParams{}, test::kinectCamera());
  BodyTrackingLoop loop(tracker, TrackFailureParams{});
  loop.reset(motion.frames[0]);
  double sum = 0, worst = 0;
  int n = 0;
  for (std::size_t f = 1; f < 91; ++f) {
    const FrameTrackRecord rec = loop.step(static_cast<int>(f), observe(model(), motion.frames[f], 100 + f));
    const double e = 1e3 * test::poseMpjpe(rest, loop.pose(), motion.frames[f]);
    sum += e, ++n, worst = std::max(worst, e);
    EXPECT_LT(e, 15.0) << "frame " << f << (rec.failed ? " (failed)" : "");
  }
  std::printf("%d frames: MPJPE mean %.2f mm, worst %.2f mm; %d failures, %d recovered\n", n,
              sum / n, worst, loop.failures(), loop.recoveries());
  EXPECT_LT(sum / n, 10.0);
  EXPECT_EQ(loop.failures(), loop.recoveries());
}

TEST_F(TrackingLoopOnRenders, DetectsAJumpFromTheEnergiesAndRecovers) {
  const JointPositions rest = bodyRestJoints(model());
  BodyTracker tracker(model(), Eigen::VectorXd(), &prior(), BodyTrackParams{}, test::kinectCamera());
  BodyTrackingLoop loop(tracker, TrackFailureParams{});
  const BodyPose still = aPose(45.0);
  loop.reset(still);
  for (int f = 1; f <= 4; ++f) {
    const FrameTrackRecord rec = loop.step(f, observe(model(), still, f));
    EXPECT_FALSE(rec.failed) << "frame " << f;
  }
  // The subject is suddenly turned 40 degrees and 0.25 m to the side: far outside one
  // frame's basin.
  BodyPose jumped = still;
  jumped.rotations[0] = Eigen::Vector3d(0, 40.0 * M_PI / 180, 0);
  jumped.translation = Eigen::Vector3d(0.25, 0, 0);
  const DepthObservation obs = observe(model(), jumped, 5);
  const FrameTrackRecord rec = loop.step(5, obs);
  EXPECT_TRUE(rec.failed) << "data RMS " << rec.dataRms() << ", behind " << rec.energies.behindPairs;
  EXPECT_EQ(loop.failures(), 1);
  // The recovery (coarse-to-fine fit from the last good pose) beats tracking the frame
  // alone. Measured: 19-44 mm after the jump against 100+ mm (the result depends on the
  // last good pose to the millimetre), and the frames after it drift to ~60 mm: the
  // recovery is the weak part of the loop (issue 13, item 3).
  BodyTracker plain(model(), Eigen::VectorXd(), &prior(), BodyTrackParams{}, test::kinectCamera());
  const double alone = 1e3 * test::poseMpjpe(rest, plain.track(obs, still).pose, jumped);
  const double recovered = 1e3 * test::poseMpjpe(rest, loop.pose(), jumped);
  std::printf("after a 40-degree, 0.25 m jump: tracked alone %.1f mm, with the recovery %.1f mm\n",
              alone, recovered);
  EXPECT_LT(recovered, 0.5 * alone);
}

TEST_F(TrackingLoopOnRenders, TheWideSearchRecoversATurnOfAThird) {
  // The subject turns 120 degrees in place between two frames: the recovery from the last
  // good pose alone ends far off (measured 359 mm); the fits from the last good pose turned
  // about the vertical find it (12 mm). The wrong fit passes the check, so this needs the
  // search on every failed frame (`recovery_search_always`, off by default: on the default
  // sequences it traded unrecovered runs for a lower mean). A half turn is not even
  // detected: the back of the body explains the depth as well as its front.
  const JointPositions rest = bodyRestJoints(model());
  BodyTracker tracker(model(), Eigen::VectorXd(), &prior(), BodyTrackParams{}, test::kinectCamera());
  TrackFailureParams wide;
  wide.searchAlways = true;
  wide.maxTurnDegPerFrame = wide.maxTurnDeg = 180.0;  // a third of a turn in one frame: not refused here
  BodyTrackingLoop loop(tracker, wide);
  const BodyPose still = aPose(45.0);
  loop.reset(still);
  for (int f = 1; f <= 3; ++f) EXPECT_FALSE(loop.step(f, observe(model(), still, f)).failed);
  const BodyPose turned = BodyTrackingLoop::turnedAboutVertical(still, 2 * M_PI / 3);
  const FrameTrackRecord rec = loop.step(4, observe(model(), turned, 4));
  EXPECT_TRUE(rec.failed);
  EXPECT_TRUE(rec.recovered);
  const double e = 1e3 * test::poseMpjpe(rest, loop.pose(), turned);
  std::printf("after a 120-degree turn: %.1f mm (%d iterations)\n", e, rec.iterations);
  EXPECT_LT(e, 15.0);
  TrackFailureParams narrow = wide;
  narrow.searchYawsDeg.clear();
  BodyTrackingLoop without(tracker, narrow);
  without.reset(still);
  for (int f = 1; f <= 3; ++f) without.step(f, observe(model(), still, f));
  without.step(4, observe(model(), turned, 4));
  const double alone = 1e3 * test::poseMpjpe(rest, without.pose(), turned);
  std::printf("  without the wide search: %.1f mm\n", alone);
  EXPECT_GT(alone, 2 * e);
}

TEST_F(TrackingLoopOnRenders, TurningAboutTheVerticalKeepsThePelvisInPlace) {
  const JointPositions rest = bodyRestJoints(model());
  BodyPose p = aPose(30.0);
  p.rotations[0] = Eigen::Vector3d(0.1, 0.4, -0.05);
  p.translation = Eigen::Vector3d(0.2, 0.1, -0.3);
  const BodyPose q = BodyTrackingLoop::turnedAboutVertical(p, 0.7);
  const JointPositions a = posedJoints(rest, p), b = posedJoints(rest, q);
  EXPECT_LT((a[0] - b[0]).norm(), 1e-12);  // the pelvis
  for (int k = 1; k < kJointCount; ++k) {  // every joint turned 0.7 rad about y through it
    const Eigen::Vector3d expect = a[0] + Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()) * (a[k] - a[0]);
    EXPECT_LT((b[k] - expect).norm(), 1e-9) << "joint " << k;
  }
  for (int k = 1; k < kJointCount; ++k) EXPECT_EQ(q.rotations[k], p.rotations[k]);
}

TEST(TrackingLoop, ConstantVelocityPredictionRepeatsTheLastStep) {
  BodyPose a, b;
  a.rotations[3] = Eigen::Vector3d(0.1, 0.0, 0.0);
  b.rotations[3] = Eigen::Vector3d(0.3, 0.0, 0.0);
  a.rotations[0] = Eigen::Vector3d(0, 3.0, 0);  // across pi: the turn goes on, no flip
  b.rotations[0] = Eigen::Vector3d(0, 3.1, 0);
  a.translation = Eigen::Vector3d(0, 0.9, 0);
  b.translation = Eigen::Vector3d(0.02, 0.9, -0.01);
  const BodyPose p = BodyTrackingLoop::predict(a, b);
  EXPECT_LT((p.rotations[3] - Eigen::Vector3d(0.5, 0, 0)).norm(), 1e-12);
  EXPECT_NEAR(rotationAngleBetween(p.rotations[0], Eigen::Vector3d(0, 3.2, 0)), 0.0, 1e-12);
  EXPECT_LT((p.translation - Eigen::Vector3d(0.04, 0.9, -0.02)).norm(), 1e-15);
}

TEST(FacingTurn, IsTheFacingAngleOnTheFloor) {
  BodyPose a = aPose(30.0), b = a;
  a.rotations[0] = Eigen::Vector3d(0, 0.7, 0);
  EXPECT_NEAR(facingTurn(a, b), 0.7, 1e-12);
  a.rotations[0] = Eigen::Vector3d(0, 3.0, 0);
  b.rotations[0] = Eigen::Vector3d(0, -3.0, 0);
  EXPECT_NEAR(facingTurn(a, b), 2 * M_PI - 6.0, 1e-12);  // across pi
  b = BodyTrackingLoop::turnedAboutVertical(a, 0.4);
  b.rotations[0] = matrixToAxisAngle(axisAngleToMatrix(b.rotations[0]) *
                                     axisAngleToMatrix(Eigen::Vector3d(0.3, 0, 0)));  // a bow
  EXPECT_NEAR(facingTurn(a, b), 0.4, 1e-12);
}

TEST(TrackingCheckpoint, KeepsTheShapeAndRefusesABadOne) {
  test::TempDir tmp;
  TrackingCheckpoint c;
  c.nextFrame = 4;
  c.poses.resize(2);
  c.rows = {"a\n", "b\n"};
  c.shape = {0.25, -1.5, 1.0 / 3.0};
  writeTrackingCheckpoint(tmp.path() / "c.json", c);
  const TrackingCheckpoint back = readTrackingCheckpoint(tmp.path() / "c.json");
  EXPECT_EQ(back.shape, c.shape);  // doubles round-trip exactly
  EXPECT_EQ(back.nextFrame, 4);
  std::string text = readTextFile(tmp.path() / "c.json");
  const std::size_t at = text.find("-1.5");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 4, "\"x\"");
  writeTextFile(tmp.path() / "bad.json", text);
  EXPECT_THROW(readTrackingCheckpoint(tmp.path() / "bad.json"), InputError);
}

}  // namespace
}  // namespace simulcap
