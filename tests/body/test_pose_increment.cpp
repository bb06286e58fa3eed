// The tracker's step parametrisation (PoseIncrement.h): the inverse left Jacobian, the
// per-joint map delta_k -> theta_k and its exact derivative against central differences,
// equality with applyPoseIncrement, and a 360-degree turn tracked frame by frame by
// Gauss-Newton on the root's increment: every step small, the rotation continuous.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>

#include "body/DefaultBody.h"
#include "body/Kinematics.h"
#include "body/PoseIncrement.h"
#include "body/Skinning.h"

namespace simulcap {
namespace {

BodyPose strangePose() {
  BodyPose pose;
  for (int k = 0; k < kJointCount; ++k) {
    pose.rotations[k] = Eigen::Vector3d(std::sin(1.3 * k + 0.2), std::cos(0.7 * k), std::sin(2.1 * k)) * 0.6;
  }
  pose.rotations[0] = Eigen::Vector3d(0.1, 3.0, -0.2);  // the root near pi
  pose.rotations[5] = Eigen::Vector3d(0.0, 0.0, 3.1);   // and a knee
  pose.translation = Eigen::Vector3d(0.1, 0.9, -0.3);
  return pose;
}

TEST(So3, InverseLeftJacobianInvertsTheLeftJacobianUpToPiAndBeyond) {
  for (const Eigen::Vector3d& w :
       {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1e-7, 0, 0), Eigen::Vector3d(3e-5, -2e-5, 1e-5),
        Eigen::Vector3d(0.3, -0.2, 0.5), Eigen::Vector3d(0, M_PI, 0),
        Eigen::Vector3d(M_PI - 1e-9, 0, 0), Eigen::Vector3d(2.0, 3.0, -1.0),
        Eigen::Vector3d(0, 0, 5.5)}) {
    EXPECT_LT((so3LeftJacobianInverse(w) * so3LeftJacobian(w) - Eigen::Matrix3d::Identity()).norm(),
              1e-12) << w.transpose();
  }
}

TEST(PoseLinearization, StepsEqualApplyPoseIncrementAndItsJacobianIsExactAnywhere) {
  const BodyPose pose = strangePose();
  const PoseLinearization lin = PoseLinearization::at(pose);
  double delta[75];
  for (int i = 0; i < 75; ++i) delta[i] = 0.2 * std::sin(0.9 * i + 0.4);
  BodyPose viaApply = pose;
  applyPoseIncrement(delta, viaApply);
  const BodyPose viaLin = lin.apply(delta);
  for (int k = 0; k < kJointCount; ++k) EXPECT_EQ(viaLin.rotations[k], viaApply.rotations[k]) << k;
  EXPECT_EQ(viaLin.translation, viaApply.translation);

  // d theta_k / d delta_k against central differences, at delta = 0 and away from it.
  for (int k : {0, 5, 12, 20}) {
    for (double scale : {0.0, 1.0}) {
      const Eigen::Vector3d d0 = scale * Eigen::Vector3d(delta[3 * k], delta[3 * k + 1], delta[3 * k + 2]);
      Eigen::Matrix3d J;
      const Eigen::Vector3d theta = lin.jointRotation(k, d0, &J);
      Eigen::Matrix3d numeric;
      for (int c = 0; c < 3; ++c) {
        Eigen::Vector3d dp = d0, dm = d0;
        dp[c] += 1e-6, dm[c] -= 1e-6;
        numeric.col(c) = (lin.jointRotation(k, dp) - lin.jointRotation(k, dm)) / 2e-6;
      }
      EXPECT_LT((J - numeric).norm(), 1e-6 * (1 + J.norm())) << "joint " << k << " scale " << scale;
      if (scale == 0.0) {
        EXPECT_EQ(theta, pose.rotations[k]);
        EXPECT_LT((J * rotationIncrementPerAxisAngle(pose, k) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
      }
    }
  }
  EXPECT_THROW(lin.jointRotation(24, Eigen::Vector3d::Zero()), std::invalid_argument);
}

TEST(PoseLinearization, AFullTurnTrackedByRootIncrementsStaysContinuous) {
  // A body turning 360 degrees about the vertical in 90 frames, tilted 8 degrees and
  // swaying, tracked frame by frame from the previous frame's solution: Gauss-Newton on
  // (delta_root, t) against the posed joints (d p_k / d delta_0 = -[p_k - p_0]x, d/dt = I).
  const JointPositions rest = defaultBodyGeneratorJoints();
  const int frames = 90;
  auto truth = [&](int f) {
    BodyPose p;
    const double yaw = 2 * M_PI * f / frames;
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix() *
        Eigen::AngleAxisd(0.14 * std::cos(3 * yaw), Eigen::Vector3d(1, 0, 0.3).normalized()).toRotationMatrix();
    p.rotations[0] = matrixToAxisAngle(R);
    p.rotations[16] = Eigen::Vector3d(0, 0, -0.8);  // arms down (A-pose)
    p.rotations[17] = Eigen::Vector3d(0, 0, 0.8);
    p.translation = Eigen::Vector3d(0.02 * std::sin(yaw), 0.9, 0.01 * f / frames);
    return p;
  };
  BodyPose track = truth(0);
  int wraps = 0;
  double largestStep = 0;
  for (int f = 1; f <= frames; ++f) {
    const BodyPose target = truth(f % frames);
    const JointPositions want = posedJoints(rest, target);
    const Eigen::Vector3d before = track.rotations[0];
    for (int it = 0; it < 4; ++it) {
      const JointPositions have = posedJoints(rest, track);
      Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
      for (int k = 0; k < kJointCount; ++k) {
        Eigen::Matrix<double, 3, 6> J;
        const Eigen::Vector3d r = have[k] - have[0];
        J.leftCols<3>() << 0, r.z(), -r.y(), -r.z(), 0, r.x(), r.y(), -r.x(), 0;
        J.rightCols<3>().setIdentity();
        H += J.transpose() * J;
        g += J.transpose() * (want[k] - have[k]);
      }
      const Eigen::Matrix<double, 6, 1> step = H.ldlt().solve(g);
      double delta[75] = {};
      for (int c = 0; c < 3; ++c) delta[c] = step[c], delta[72 + c] = step[3 + c];
      if (it == 0) largestStep = std::max(largestStep, step.head<3>().norm());
      track = PoseLinearization::at(track).apply(delta);
    }
    // Solved: the rotation equals the truth's, and moved by about one frame's turn.
    EXPECT_LT(rotationAngleBetween(track.rotations[0], target.rotations[0]), 1e-9) << "frame " << f;
    EXPECT_LT((track.translation - target.translation).norm(), 1e-9) << "frame " << f;
    EXPECT_LT(rotationAngleBetween(before, track.rotations[0]), 2 * M_PI / frames + 0.05) << f;
    if ((track.rotations[0] - before).norm() > 1.0) ++wraps;  // the canonical log's wrap
  }
  EXPECT_LT(largestStep, 2 * M_PI / frames + 0.05);  // no step ever crosses the wrap
  EXPECT_GE(wraps, 1);  // the stored axis-angle does wrap at pi (PoseIncrement.h)
}

}  // namespace
}  // namespace simulcap
