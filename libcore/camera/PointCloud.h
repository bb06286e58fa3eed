#pragma once
/// @file PointCloud.h
/// @brief Depth image (float metres) to camera-frame points with per-pixel normals.
///
/// Pixel (u, v) with depth z back-projects to P(u, v) = (z (u - cx) / fx, z (v - cy) / fy, z).
/// Its normal is the cross product of the image-space tangents
///   n = normalize(dP/dv x dP/du),
/// with dP/du = P(u+1, v) - P(u-1, v) (central difference) where both neighbours are valid,
/// else the one-sided difference towards the valid neighbour. A neighbour only counts if
/// it has a measurement and |z_neighbour - z| <= normal_max_depth_jump_m, so no normal is
/// taken across a depth discontinuity. The normal is flipped if needed to face the camera
/// (n . P < 0). Pixels without a valid normal (no usable neighbour in u or in v, or a
/// degenerate cross product) are DROPPED from the cloud.

#include "camera/DepthImage.h"
#include "camera/PinholeCamera.h"

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace simulcap {

/// Flat arrays, one entry per kept pixel, in row-major pixel order.
struct PointCloud {
  std::vector<Eigen::Vector3f> points;   ///< camera frame, metres
  std::vector<Eigen::Vector3f> normals;  ///< unit length, facing the camera
  std::vector<std::int32_t> pixels;      ///< pixel index v * width + u

  /// @brief Number of points.
  std::size_t size() const { return points.size(); }
  /// @brief True without points.
  bool empty() const { return points.empty(); }
  /// @brief Remove all points, keeping the capacity.
  void clear() {
    points.clear();
    normals.clear();
    pixels.clear();
  }
};

/// @brief Back-project every pixel of @p depth_m (CV_32FC1, metres, 0 = none) that has a
/// valid normal; see the file comment for the normal. Uses params.normal_max_depth_jump_m.
/// Parallel over rows (TBB); the result does not depend on the thread count.
/// @p out is overwritten, its capacity reused.
void depthToPointCloud(const cv::Mat& depth_m, const PinholeCamera& camera,
                       const DepthParams& params, PointCloud& out);

/// @brief Convenience overload returning a new cloud.
PointCloud depthToPointCloud(const cv::Mat& depth_m, const PinholeCamera& camera,
                             const DepthParams& params);

/// @brief The camera-frame normals of @p depth_m as an image: CV_32FC3 (x, y, z), zero where
/// a pixel has no valid normal (the file comment's rule).
cv::Mat normalMap(const cv::Mat& depth_m, const PinholeCamera& camera, const DepthParams& params);
/// @brief Normal map preview of a depth image: CV_8UC3 (BGR order, as cv::imwrite expects)
/// with RGB = 255 * (n + 1) / 2 of the camera-frame normal, black where no normal.
cv::Mat normalPreview(const cv::Mat& depth_m, const PinholeCamera& camera,
                      const DepthParams& params);

}  // namespace simulcap
