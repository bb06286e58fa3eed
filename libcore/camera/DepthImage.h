#pragma once
/// @file DepthImage.h
/// @brief Depth images in metres and the parameters of the depth kernels.
///
/// On disk depth is a 16-bit PNG (CV_16UC1) in units of 1 / depth_scale metres (1000 =
/// millimetres), 0 meaning "no measurement". In memory the kernels use float metres
/// (CV_32FC1) with the same convention: 0 (never negative, never NaN) = no measurement.

#include <opencv2/core/mat.hpp>

namespace simulcap {

/// @brief Parameters of the depth kernels; the field names are the keys of the "depth"
/// section of configs/default.jsonc (the defaults here are the same values).
struct DepthParams {
  float min_m = 0.3f;                     ///< measurements nearer than this are dropped
  float max_m = 4.0f;                     ///< and farther than this
  int bilateral_radius_px = 3;            ///< window half-size of the bilateral filter
  float bilateral_sigma_px = 2.0f;        ///< spatial sigma in pixels
  float bilateral_sigma_m = 0.02f;        ///< range sigma in metres
  float normal_max_depth_jump_m = 0.05f;  ///< no normal across a larger depth step

  /// @brief The "depth" section of @p config; UsageError naming the key on a bad value.
  static DepthParams fromConfig(const class Config& config);
};

/// @brief Raw 16-bit depth to float metres: z = raw / depth_scale, set to 0 where raw is 0
/// or z lies outside [min_m, max_m]. @p raw must be CV_16UC1, @p depth_scale > 0.
/// @return CV_32FC1 of the same size.
cv::Mat depthToMetres(const cv::Mat& raw, double depth_scale, float min_m, float max_m);

/// @brief As above with the range of @p params (min_m, max_m).
inline cv::Mat depthToMetres(const cv::Mat& raw, double depth_scale, const DepthParams& params) {
  return depthToMetres(raw, depth_scale, params.min_m, params.max_m);
}

/// @brief Float metres to raw 16-bit depth: raw = round(z * depth_scale) clamped to
/// [0, 65535]; z <= 0 or non-finite gives 0. @p metres must be CV_32FC1.
/// @return CV_16UC1 of the same size.
cv::Mat depthFromMetres(const cv::Mat& metres, double depth_scale);

}  // namespace simulcap
