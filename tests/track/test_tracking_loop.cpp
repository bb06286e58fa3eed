// The per-frame loop (TrackingLoop.h) on a rendered bare body performing (the built-in
// procedural performance, Kinect noise): every frame tracked from the prediction, and a
// sudden jump detected from the energies and recovered.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>

#include "BodyAndPrior.h"
#include "PoseError.h"
#include "RenderedBody.h"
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

}  // namespace
}  // namespace simulcap
