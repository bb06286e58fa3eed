#pragma once
/// @file TrackPreview.h
/// @brief The picture of a tracked frame: the depth (fixed colormap of the contact sheets)
/// with the posed body's silhouette tinted white over it and its outline drawn, so a
/// person sees at once where body and depth disagree.

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "camera/PinholeCamera.h"
#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief CV_8UC3 (BGR): @p depthM (CV_32FC1 metres) coloured, @p worldBody (world frame)
/// rendered by @p camera through @p worldToMain as a 40 % white tint and a 1-px outline.
cv::Mat trackPreview(const cv::Mat& depthM, const PinholeCamera& camera,
                     const Eigen::Matrix4d& worldToMain, const TriMesh& worldBody);

}  // namespace simulcap
