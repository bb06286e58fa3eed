// The per-frame tracker on rendered bare bodies (tests/support/RenderedBody.h): from
// starts perturbed by up to 20 degrees per joint and 10 cm at the root, the pose is
// recovered on clean depth and with the Kinect sensor model.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <algorithm>
#include <random>
#include <vector>

#include "BodyAndPrior.h"
#include "PoseError.h"
#include "RenderedBody.h"
#include "body/DefaultBody.h"
#include "body/Kinematics.h"
#include "body/BodyModelIO.h"
#include "track/BodyTracker.h"

namespace simulcap {
namespace {

class BodyTrackerOnRenders : public test::BodyAndPriorTest {};

/// @brief A random rotation of at most @p maxDeg degrees.
Eigen::Matrix3d randomRotation(std::mt19937& rng, double maxDeg) {
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  return Eigen::AngleAxisd(maxDeg * M_PI / 180 * u(rng), axis).toRotationMatrix();
}

/// @brief @p pose with every joint but the hands turned by up to @p maxDeg and the root
/// moved by up to @p maxM.
BodyPose perturbed(const BodyPose& pose, unsigned seed, double maxDeg, double maxM) {
  std::mt19937 rng(seed);
  BodyPose p = pose;
  for (int k = 0; k < 22; ++k) {
    p.rotations[k] = matrixToAxisAngle(randomRotation(rng, maxDeg) * axisAngleToMatrix(p.rotations[k]));
  }
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  p.translation += Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized() * maxM * u(rng);
  return p;
}

/// @brief A natural pose: A-pose, elbows and knees bent a little, turned 20 degrees.
BodyPose testPose(int variant) {
  BodyPose p = aPose(45.0);
  p.rotations[0] = Eigen::Vector3d(0, 0.35 * (variant - 1), 0);
  p.rotations[18] = Eigen::Vector3d(0, -0.3 - 0.2 * variant, 0);  // left elbow
  p.rotations[19] = Eigen::Vector3d(0, 0.4, 0);                   // right elbow
  p.rotations[4] = Eigen::Vector3d(0.2 * variant, 0, 0);          // left knee
  p.rotations[1] = Eigen::Vector3d(-0.15 * variant, 0, 0.05);     // left hip
  return p;
}

/// @brief Fits 3 poses from 3 perturbed starts each; returns the MPJPEs (mm).
std::vector<double> recover(const BodyModel& model, const PosePrior& prior, bool noisy) {
  const Eigen::Matrix4d T = test::frontCamera();
  const JointPositions rest = bodyRestJoints(model);
  BodyTrackParams params;
  BodyTracker tracker(model, Eigen::VectorXd(), &prior, params, test::kinectCamera());
  std::vector<double> errors;
  for (int variant = 0; variant < 3; ++variant) {
    const BodyPose truth = testPose(variant);
    const cv::Mat depth = test::renderBodyDepth(model, truth, Eigen::VectorXd(), T, noisy, 7 + variant);
    const DepthObservation obs =
        makeDepthObservation(depth, cv::Mat(), test::kinectCamera(), T, DepthParams{});
    for (unsigned seed = 1; seed <= 3; ++seed) {
      const BodyPose start = perturbed(truth, 100 * variant + seed, 20.0, 0.10);
      const BodyTrackResult r = tracker.fit(obs, start);
      errors.push_back(test::poseMpjpe(rest, r.pose, truth) * 1e3);
      std::printf("%s pose %d start %u: MPJPE %.1f -> %.2f mm (data %d pairs %.2e m^2, behind %d "
                  "%.2e m^2, prior %.1f)\n",
                  noisy ? "noisy" : "clean", variant, seed, test::poseMpjpe(rest, start, truth) * 1e3,
                  errors.back(), r.energies.dataPairs, r.energies.data, r.energies.behindPairs,
                  r.energies.behind, r.energies.prior);
    }
  }
  return errors;
}

int countBelow(const std::vector<double>& v, double limit) {
  return static_cast<int>(std::count_if(v.begin(), v.end(), [&](double e) { return e < limit; }));
}

// Measured (this build): clean 3.2-3.4 mm for all 9 starts (before the behind term's
// normal gate, one ended with the left foot turned backwards behind the heel: 11.5 mm).
// Noisy 4.0-7.5 mm.
TEST_F(BodyTrackerOnRenders, RecoversThePoseOnCleanDepth) {
  const std::vector<double> e = recover(model(), prior(), false);
  EXPECT_EQ(countBelow(e, 5.0), 9);
}

TEST_F(BodyTrackerOnRenders, RecoversThePoseWithSensorNoise) {
  const std::vector<double> e = recover(model(), prior(), true);
  EXPECT_EQ(countBelow(e, 10.0), 9);
}

}  // namespace
}  // namespace simulcap
