#pragma once
/// @file BodyMesh.h
/// @brief A body model posed into a TriMesh, and its pictures (for the CLI, previews and
/// the synthetic data), on top of Skinning.h.

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "body/BodyModel.h"
#include "body/Skeleton.h"
#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief The model at shape @p beta (empty = mean) and @p pose, in the body frame, with
/// vertex normals and part colours (computed once per call: not for the tracker's loop).
TriMesh posedBodyMesh(const BodyModel& model, const BodyPose& pose,
                      const Eigen::VectorXd& beta = {});

/// @brief Colour of a body part in previews (sRGB).
Rgb8 bodyPartColor(BodyPart part);

/// @brief Body-frame (y up) to OpenCV camera frame (y down) as seen by a camera in front of
/// the body: a 180 degree rotation about x, (x, y, z) -> (x, -y, -z).
TriMesh bodyToCameraFrame(const TriMesh& bodyFrameMesh);

/// @brief The A-pose of the turn-around: the T-pose with both arms lowered by @p degrees.
BodyPose aPose(double degrees = 45.0);

/// @brief Turntable picture (4 views) of each mesh in @p bodyFrameMeshes, one row each, all
/// framed by one box so that sizes compare between rows.
cv::Mat bodyTurntable(const std::vector<TriMesh>& bodyFrameMeshes, int views = 4);

}  // namespace simulcap
