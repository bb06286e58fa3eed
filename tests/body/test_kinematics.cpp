#include <gtest/gtest.h>

#include <cmath>

#include "body/Kinematics.h"

namespace simulcap {
namespace {

JointPositions chainRest() {
  JointPositions j;
  for (int k = 0; k < kJointCount; ++k) j[k] = Eigen::Vector3d(0.01 * k, 0.1 * k, 0.0);
  return j;
}

TEST(Skeleton, TreeIsTopologicallyOrderedAndNamed) {
  EXPECT_EQ(kJointParents[0], -1);
  for (int k = 1; k < kJointCount; ++k) EXPECT_LT(kJointParents[k], k);
  EXPECT_EQ(jointIndex("left_wrist"), kLeftWrist);
  EXPECT_EQ(jointIndex("right_hand"), 23);
  EXPECT_EQ(jointIndex("tail"), -1);
  EXPECT_EQ(kJointParents[kLeftShoulder], kLeftCollar);
  EXPECT_EQ(kJointParents[kHead], kNeck);
}

TEST(Kinematics, AxisAngleRoundTripAndSmallAngles) {
  const Eigen::Vector3d w(0.3, -1.2, 0.7);
  EXPECT_TRUE(matrixToAxisAngle(axisAngleToMatrix(w)).isApprox(w, 1e-12));
  const Eigen::Matrix3d tiny = axisAngleToMatrix(Eigen::Vector3d(1e-14, 0, 0));
  EXPECT_NEAR((tiny.transpose() * tiny - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-15);
  EXPECT_TRUE(axisAngleToMatrix(Eigen::Vector3d::Zero()).isIdentity());
}

TEST(Kinematics, RestPoseReproducesRestJointsPlusTranslation) {
  const JointPositions rest = chainRest();
  BodyPose pose;
  pose.translation = Eigen::Vector3d(1, 2, 3);
  const JointPositions p = posedJoints(rest, pose);
  for (int k = 0; k < kJointCount; ++k) {
    EXPECT_TRUE(p[k].isApprox(rest[k] + pose.translation, 1e-12)) << k;
  }
}

TEST(Kinematics, RotatingAJointMovesOnlyItsSubtree) {
  const JointPositions rest = chainRest();
  BodyPose pose;
  pose.rotations[kLeftShoulder] = Eigen::Vector3d(0, 0, M_PI / 2);  // 90 deg about z
  const JointPositions p = posedJoints(rest, pose);
  EXPECT_TRUE(p[kRightElbow].isApprox(rest[kRightElbow], 1e-12));
  EXPECT_TRUE(p[kLeftShoulder].isApprox(rest[kLeftShoulder], 1e-12));
  const Eigen::Vector3d bone = rest[kLeftElbow] - rest[kLeftShoulder];
  const Eigen::Vector3d expected = rest[kLeftShoulder] + Eigen::Vector3d(-bone.y(), bone.x(), bone.z());
  EXPECT_TRUE(p[kLeftElbow].isApprox(expected, 1e-12));
  EXPECT_NEAR((p[kLeftHand] - p[kLeftWrist]).norm(), (rest[kLeftHand] - rest[kLeftWrist]).norm(), 1e-12);
}

}  // namespace
}  // namespace simulcap
