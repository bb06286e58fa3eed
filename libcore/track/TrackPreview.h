#pragma once
/// @file TrackPreview.h
/// @brief The picture of a tracked frame: the depth (fixed colormap of the contact sheets)
/// with the posed body's silhouette tinted violet over it and its outline drawn in white,
/// so a person sees at once where body and depth disagree (depth outside the tint: body
/// missing; tint over the background colours: body where nothing was measured).

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "camera/PinholeCamera.h"
#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief CV_8UC3 (BGR): @p depthM (CV_32FC1 metres) coloured, @p worldBody (world frame)
/// rendered by @p camera through @p worldToMain as a 50 % violet tint and a 1-px outline.
cv::Mat trackPreview(const cv::Mat& depthM, const PinholeCamera& camera,
                     const Eigen::Matrix4d& worldToMain, const TriMesh& worldBody);

}  // namespace simulcap
