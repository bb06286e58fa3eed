#pragma once
/// @file PoseIncrement.h
/// @brief The tracker's step parametrisation: per-joint world-axis increments delta_k at a
/// linearisation pose (Skinning.h's convention), and the chain rule from them to the
/// joints' axis-angles for the terms that see axis-angles (the pose prior).
///
/// At the linearisation pose theta^0 with world rotations Q (jointWorldRotations), an
/// increment delta_k rotates joint k's subtree about its posed position:
///
///   theta_k(delta_k) = log( Rot(u_k) Rot(theta^0_k) ),   u_k = Q_parent(k)^T delta_k
///
/// (applyPoseIncrement applies the same map to every joint). It depends on delta_k alone,
/// so a solver can give each joint its own 3-D parameter block. Its derivative, exact at
/// any delta (Rot(w + dw) = Rot(J_l(w) dw) Rot(w) on both sides of the log):
///
///   d theta_k / d delta_k = J_l(theta_k)^-1 J_l(u_k) Q_parent(k)^T,
///
/// = J_l(theta^0_k)^-1 Q_parent(k)^T at delta = 0, the inverse of
/// rotationIncrementPerAxisAngle. Because the blocks are increments, not axis-angles, a
/// turn of any size keeps every step small: the root's stored axis-angle still wraps at
/// pi (the canonical log, |theta| <= pi), but no solver ever steps across that wrap, and no
/// continuous axis-angle exists for a full turn anyway (a 360-degree turn is a loop in
/// SO(3) that cannot be contracted; any continuous lift must end at |theta| = 2 pi, where
/// exp is singular). Compare rotations on SO(3) (rotationAngleBetween), not axis-angles.

#include <Eigen/Core>
#include <array>

#include "body/Skeleton.h"

namespace simulcap {

/// @brief SO(3)'s inverse left Jacobian,
///   J_l(w)^-1 = I - 1/2 [w]x + (1/a^2 - cot(a/2) / (2a)) [w]x^2,   a = |w| < 2 pi,
/// with the series 1/12 + a^2/720 for the coefficient below a = 1e-4 (the closed form
/// cancels there); the cot form stays finite at a = pi where (1 + cos a)/(2 a sin a) is 0/0.
Eigen::Matrix3d so3LeftJacobianInverse(const Eigen::Vector3d& w);

/// @brief Angle in radians of Rot(a)^T Rot(b): the distance of two rotations on SO(3).
double rotationAngleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

/// @brief A linearisation pose and its parent rotations, prepared once per outer iteration.
struct PoseLinearization {
  BodyPose pose;                                          ///< theta^0, t^0
  std::array<Eigen::Matrix3d, kJointCount> parentRotations;  ///< Q_parent(k); I for the root

  /// @brief Prepares @p pose (its world rotations, as skinBody multiplies them).
  static PoseLinearization at(const BodyPose& pose);

  /// @brief theta_k(delta_k) above, and d theta_k / d delta_k into @p jacobian if not null.
  Eigen::Vector3d jointRotation(int joint, const Eigen::Vector3d& delta,
                                Eigen::Matrix3d* jacobian = nullptr) const;

  /// @brief The pose after the step @p delta (75 numbers: delta_0..delta_23, translation):
  /// applyPoseIncrement(delta, pose) without recomputing the world rotations.
  BodyPose apply(const double* delta) const;
};

}  // namespace simulcap
