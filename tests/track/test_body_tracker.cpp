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

/// @brief Renders the body at +-1 sd of coefficients @p coefficients (A-pose facing the
/// camera, as on the first turn-around frame) and initialises from the A-pose at the mean
/// shape, 5 cm off; returns the worst coefficient error (sd) and the MPJPE (mm) of each.
std::vector<std::pair<double, double>> initialiseShapes(const BodyModel& model, const PosePrior& prior,
                                                        const std::vector<int>& coefficients, bool noisy) {
  const Eigen::Matrix4d T = test::frontCamera();
  std::vector<std::pair<double, double>> out;
  for (int c : coefficients) {
    for (double sign : {1.0, -1.0}) {
      Eigen::VectorXd beta = Eigen::VectorXd::Zero(model.shapeCount());
      beta[c] = sign;
      BodyPose truth = aPose(45.0);
      truth.rotations[18] = Eigen::Vector3d(0, -0.2, 0);
      truth.rotations[19] = Eigen::Vector3d(0, 0.2, 0);
      const cv::Mat depth = test::renderBodyDepth(model, truth, beta, T, noisy, 11 + c);
      const DepthObservation obs =
          makeDepthObservation(depth, cv::Mat(), test::kinectCamera(), T, DepthParams{});
      BodyTracker tracker(model, Eigen::VectorXd(), &prior, BodyTrackParams{}, test::kinectCamera());
      BodyPose start = aPose(45.0);
      start.translation += Eigen::Vector3d(0.03, 0.0, -0.04);
      const BodyTrackResult r = tracker.fitWithShape(obs, start);
      const Eigen::VectorXd d = tracker.shape() - beta;
      const double mm = mpjpe(toJointSet(posedJoints(bodyRestJoints(model, tracker.shape()), r.pose)),
                              toJointSet(posedJoints(bodyRestJoints(model, beta), truth))) * 1e3;
      out.emplace_back(d.cwiseAbs().maxCoeff(), mm);
      std::printf("%s %s %+.0f sd: worst coefficient error %.2f sd, MPJPE %.1f mm; beta", noisy ? "noisy" : "clean",
                  model.shapeNames[c].c_str(), sign, out.back().first, mm);
      for (int k = 0; k < d.size(); ++k) std::printf(" %+.2f", tracker.shape()[k]);
      std::printf("\n");
    }
  }
  return out;
}

// Measured (this build): MPJPE 0.5-1.1 mm for all 20; the worst coefficient error 0.10-0.29
// sd for 18 of the 20 bodies, 0.36 sd for height +1 (found as height +0.69 with leg_length
// +0.36 and torso_length +0.30: the basis is physical, not decorrelated, and height is
// nearly a sum of the lengths) and 0.42 sd for torso_length -1 (-0.60, height -0.39).
// Before the pose prior was dropped from the shape solve every coefficient was off by the
// same 0.2-0.8 sd; before the stature initialisation height +1 ran to the 3 sd clamp.
// With the sensor noise (not asserted): 0.48-1.66 sd, MPJPE 4.0-8.5 mm.
TEST_F(BodyTrackerOnRenders, InitialisesTheShapeOnCleanDepth) {
  std::vector<int> all(static_cast<std::size_t>(model().shapeCount()));
  for (int c = 0; c < model().shapeCount(); ++c) all[c] = c;
  int within = 0;
  for (const auto& [sd, mm] : initialiseShapes(model(), prior(), all, false)) {
    within += sd < 0.3;
    EXPECT_LT(sd, 0.5);
    EXPECT_LT(mm, 15.0);
  }
  EXPECT_GE(within, 18);
}

TEST_F(BodyTrackerOnRenders, DoesNotEstimateTheShapeOfAPersonalisedBody) {
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(model().shapeCount());
  beta[1] = 1.0;
  const BodyModel personal = bodyAtShape(model(), beta);
  ASSERT_TRUE(personal.shapeDirs.isZero(0.0f));
  const Eigen::Matrix4d T = test::frontCamera();
  const cv::Mat depth = test::renderBodyDepth(personal, aPose(45.0), Eigen::VectorXd(), T, false);
  const DepthObservation obs = makeDepthObservation(depth, cv::Mat(), test::kinectCamera(), T, DepthParams{});
  BodyTracker tracker(personal, Eigen::VectorXd(), &prior(), BodyTrackParams{}, test::kinectCamera());
  EXPECT_FALSE(tracker.hasShapeSpace());
  const BodyTrackResult r = tracker.fitWithShape(obs, aPose(45.0));
  EXPECT_EQ(tracker.shape().size(), 0);
  EXPECT_LT(test::poseMpjpe(bodyRestJoints(personal), r.pose, aPose(45.0)) * 1e3, 5.0);
}

TEST(BodyAtShape, BakesTheShapeIntoTheTemplate) {
  const BodyModel model = makeDefaultBody();
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(model.shapeCount());
  beta[0] = 0.7, beta[4] = -1.2;
  const BodyModel baked = bodyAtShape(model, beta);
  EXPECT_TRUE(baked.shapeDirs.isZero(0.0f));
  EXPECT_EQ(baked.shapeDirs.cols(), model.shapeCount());
  const TriMesh a = posedBodyMesh(model, aPose(30.0), beta), b = posedBodyMesh(baked, aPose(30.0), Eigen::VectorXd());
  double worst = 0;
  for (std::size_t i = 0; i < a.vertices.size(); ++i) worst = std::max(worst, double((a.vertices[i] - b.vertices[i]).norm()));
  EXPECT_LT(worst, 1e-5);
  EXPECT_EQ(bodyAtShape(model, Eigen::VectorXd::Zero(model.shapeCount())).name, model.name);
  EXPECT_THROW(bodyAtShape(model, Eigen::VectorXd::Ones(3)), std::invalid_argument);
}

}  // namespace
}  // namespace simulcap
