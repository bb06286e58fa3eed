#include "body/PoseIncrement.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "body/Kinematics.h"
#include "body/Skinning.h"

namespace simulcap {

Eigen::Matrix3d so3LeftJacobianInverse(const Eigen::Vector3d& w) {
  const double a = w.norm();
  const Eigen::Matrix3d W = skewMatrix(w);
  const double c = a < 1e-4 ? 1.0 / 12.0 + a * a / 720.0
                            : 1.0 / (a * a) - std::cos(0.5 * a) / (2.0 * a * std::sin(0.5 * a));
  return Eigen::Matrix3d::Identity() - 0.5 * W + c * W * W;
}

double rotationAngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return matrixToAxisAngle(axisAngleToMatrix(a).transpose() * axisAngleToMatrix(b)).norm();
}

PoseLinearization PoseLinearization::at(const BodyPose& pose) {
  PoseLinearization lin;
  lin.pose = pose;
  const std::array<Eigen::Matrix3d, kJointCount> Q = jointWorldRotations(pose);
  for (int k = 0; k < kJointCount; ++k) {
    const int p = kJointParents[k];
    lin.parentRotations[k] = p < 0 ? Eigen::Matrix3d::Identity() : Q[p];
  }
  return lin;
}

Eigen::Vector3d PoseLinearization::jointRotation(int joint, const Eigen::Vector3d& delta,
                                                 Eigen::Matrix3d* jacobian) const {
  if (joint < 0 || joint >= kJointCount) {
    throw std::invalid_argument("PoseLinearization::jointRotation: joint " +
                                std::to_string(joint) + " of " + std::to_string(kJointCount));
  }
  const Eigen::Matrix3d& Qp = parentRotations[joint];
  const Eigen::Vector3d u = Qp.transpose() * delta;
  const Eigen::Vector3d theta =
      delta.isZero(0.0) ? pose.rotations[joint]
                        : matrixToAxisAngle(axisAngleToMatrix(u) * axisAngleToMatrix(pose.rotations[joint]));
  if (jacobian) *jacobian = so3LeftJacobianInverse(theta) * so3LeftJacobian(u) * Qp.transpose();
  return theta;
}

BodyPose PoseLinearization::apply(const double* delta) const {
  BodyPose out = pose;
  for (int k = 0; k < kJointCount; ++k) {
    out.rotations[k] = jointRotation(k, Eigen::Vector3d(delta[3 * k], delta[3 * k + 1], delta[3 * k + 2]));
  }
  out.translation += Eigen::Vector3d(delta[3 * kJointCount], delta[3 * kJointCount + 1],
                                     delta[3 * kJointCount + 2]);
  return out;
}

}  // namespace simulcap
