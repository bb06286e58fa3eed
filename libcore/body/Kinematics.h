#pragma once
/// @file Kinematics.h
/// @brief Forward kinematics of the 24-joint tree (stateless).
///
///   G_0 = [R(theta_0) | J_0 + t],   G_k = G_parent(k) [R(theta_k) | J_k - J_parent(k)]
///
/// with R(theta) the rotation of axis-angle theta (Rodrigues) and J the rest joints. The
/// skinning transform of joint k is A_k = G_k [I | -J_k] (rest space to posed space).

#include <Eigen/Geometry>
#include <array>

#include "body/Skeleton.h"

namespace simulcap {

using JointPositions = std::array<Eigen::Vector3d, kJointCount>;
using JointTransforms = std::array<Eigen::Isometry3d, kJointCount>;

/// @brief Rotation matrix of an axis-angle vector (exact at and near zero).
Eigen::Matrix3d axisAngleToMatrix(const Eigen::Vector3d& axisAngle);
/// @brief Axis-angle vector of a rotation matrix (angle in [0, pi]).
Eigen::Vector3d matrixToAxisAngle(const Eigen::Matrix3d& rotation);
/// @brief The cross-product matrix [v]x: [v]x w = v x w.
Eigen::Matrix3d skewMatrix(const Eigen::Vector3d& v);

/// @brief World transforms G_k of every joint for @p pose on rest joints @p restJoints.
JointTransforms forwardKinematics(const JointPositions& restJoints, const BodyPose& pose);

/// @brief Posed joint positions (the translation parts of G_k).
JointPositions posedJoints(const JointPositions& restJoints, const BodyPose& pose);

/// @brief The angle (radians, [0, pi]) between the facing directions of two poses' roots
/// projected on the floor (world y up; the body faces its local +z); 0 for a root facing
/// straight up or down.
double facingTurn(const BodyPose& a, const BodyPose& b);

}  // namespace simulcap
