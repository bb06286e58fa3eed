#pragma once
/// @file DepthObservation.h
/// @brief One frame's depth as the tracker's terms read it: per pixel a world-frame point
/// and normal (organised, so projective look-ups are O(1)).
///
/// Made from depth in metres: kept inside the person mask (when given) and the depth
/// range; normals from the bilateral-filtered depth (DepthFilter.h, PointCloud.h: pixels
/// without a valid normal are dropped), points from the unfiltered depth (filtering moves
/// curved surfaces by millimetres; the zero-mean noise averages out over the pairs), both
/// moved to the world frame by world_to_main^-1.

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "camera/DepthImage.h"
#include "camera/PinholeCamera.h"

namespace simulcap {

struct DepthObservation {
  PinholeCamera camera;
  Eigen::Matrix4d worldToMain = Eigen::Matrix4d::Identity();
  std::vector<Eigen::Vector3f> points;   ///< world frame, per pixel v * width + u
  std::vector<Eigen::Vector3f> normals;  ///< world frame, unit, facing the camera
  std::vector<Eigen::Vector3f> smoothPoints;  ///< world frame, of the filtered depth (the
                                              ///< surface the behind test compares with)
  std::vector<float> depth;              ///< camera z of the point, 0 = no point
  int pointCount = 0;

  /// @brief True if pixel @p i holds a point.
  bool valid(std::size_t i) const { return depth[i] > 0.0f; }
  /// @brief The camera centre in world coordinates.
  Eigen::Vector3d cameraCentre() const;
};

/// @brief The observation of @p depthM (CV_32FC1 metres, 0 = none) restricted to @p mask
/// (CV_8UC1, non-zero = person; empty = every pixel). @p filter: normals from the
/// bilateral-filtered depth (params.bilateral_*), else from the depth itself. std::invalid_argument on wrong types or sizes.
DepthObservation makeDepthObservation(const cv::Mat& depthM, const cv::Mat& mask,
                                      const PinholeCamera& camera,
                                      const Eigen::Matrix4d& worldToMain,
                                      const DepthParams& params, bool filter = true);

}  // namespace simulcap
