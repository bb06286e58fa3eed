#include "body/Kinematics.h"

#include <cmath>

namespace simulcap {

Eigen::Matrix3d axisAngleToMatrix(const Eigen::Vector3d& axisAngle) {
  const double angle = axisAngle.norm();
  if (angle < 1e-12) {
    // First order: I + [w]x (exact to 1e-24, no division by a tiny angle).
    Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
    m(0, 1) = -axisAngle.z(), m(0, 2) = axisAngle.y();
    m(1, 0) = axisAngle.z(), m(1, 2) = -axisAngle.x();
    m(2, 0) = -axisAngle.y(), m(2, 1) = axisAngle.x();
    return m;
  }
  return Eigen::AngleAxisd(angle, axisAngle / angle).toRotationMatrix();
}

Eigen::Vector3d matrixToAxisAngle(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd aa(rotation);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d skewMatrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

JointTransforms forwardKinematics(const JointPositions& restJoints, const BodyPose& pose) {
  JointTransforms g;
  for (int k = 0; k < kJointCount; ++k) {
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.linear() = axisAngleToMatrix(pose.rotations[k]);
    const int parent = kJointParents[k];
    if (parent < 0) {
      local.translation() = restJoints[k] + pose.translation;
      g[k] = local;
    } else {
      local.translation() = restJoints[k] - restJoints[parent];
      g[k] = g[parent] * local;
    }
  }
  return g;
}

JointPositions posedJoints(const JointPositions& restJoints, const BodyPose& pose) {
  const JointTransforms g = forwardKinematics(restJoints, pose);
  JointPositions out;
  for (int k = 0; k < kJointCount; ++k) out[k] = g[k].translation();
  return out;
}

double facingTurn(const BodyPose& a, const BodyPose& b) {
  const Eigen::Vector3d fa = axisAngleToMatrix(a.rotations[0]) * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d fb = axisAngleToMatrix(b.rotations[0]) * Eigen::Vector3d::UnitZ();
  const Eigen::Vector2d pa(fa.x(), fa.z()), pb(fb.x(), fb.z());
  if (pa.norm() < 1e-9 || pb.norm() < 1e-9) return 0.0;
  return std::abs(std::atan2(pa.x() * pb.y() - pa.y() * pb.x(), pa.dot(pb)));
}

}  // namespace simulcap
