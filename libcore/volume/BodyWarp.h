#pragma once
/// @file BodyWarp.h
/// @brief The body's motion as CanonicalTsdf takes it: per-vertex skinning and the joints'
/// canonical-to-frame transforms.

#include <Eigen/Core>
#include <vector>

#include "body/BodyModel.h"
#include "body/Kinematics.h"
#include "volume/CanonicalTsdf.h"

namespace simulcap {

/// @brief The skinning of each vertex of @p model (its 4 influences).
std::vector<PointSkin> pointSkinsOf(const BodyModel& model);

/// @brief M_k = F G_k(@p to) G_k(@p from)^-1 F^-1 for the 24 joints (G_k the joints' world
/// transforms, forwardKinematics on @p restJoints; equal to A_k(to) A_k(from)^-1 of the
/// skinning transforms), in the frame F = @p worldToFrame (e.g. world_to_main: canonical
/// main-camera coordinates). A point bound to joint k at pose @p from moves to M_k x at
/// pose @p to.
std::vector<Eigen::Matrix<double, 3, 4>> relativeJointTransforms(const JointPositions& restJoints,
                                                                 const BodyPose& from, const BodyPose& to,
                                                                 const Eigen::Matrix4d& worldToFrame);

}  // namespace simulcap
