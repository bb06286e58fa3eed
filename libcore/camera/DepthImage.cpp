#include "camera/DepthImage.h"

#include "base/Error.h"
#include "config/Config.h"

#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace simulcap {

cv::Mat depthToMetres(const cv::Mat& raw, double depth_scale, float min_m, float max_m) {
  if (raw.type() != CV_16UC1)
    throw std::invalid_argument("depthToMetres: raw depth must be CV_16UC1");
  if (!(depth_scale > 0))
    throw std::invalid_argument("depthToMetres: depth_scale must be positive");
  cv::Mat out(raw.size(), CV_32FC1);
  const float inv_scale = static_cast<float>(1.0 / depth_scale);
  for (int v = 0; v < raw.rows; ++v) {
    const std::uint16_t* src = raw.ptr<std::uint16_t>(v);
    float* dst = out.ptr<float>(v);
    for (int u = 0; u < raw.cols; ++u) {
      const float z = static_cast<float>(src[u]) * inv_scale;
      dst[u] = (src[u] != 0 && z >= min_m && z <= max_m) ? z : 0.0f;
    }
  }
  return out;
}

cv::Mat depthFromMetres(const cv::Mat& metres, double depth_scale) {
  if (metres.type() != CV_32FC1)
    throw std::invalid_argument("depthFromMetres: depth must be CV_32FC1");
  if (!(depth_scale > 0))
    throw std::invalid_argument("depthFromMetres: depth_scale must be positive");
  cv::Mat out(metres.size(), CV_16UC1);
  for (int v = 0; v < metres.rows; ++v) {
    const float* src = metres.ptr<float>(v);
    std::uint16_t* dst = out.ptr<std::uint16_t>(v);
    for (int u = 0; u < metres.cols; ++u) {
      const double raw = std::round(static_cast<double>(src[u]) * depth_scale);
      // !(raw > 0) also catches NaN; +inf clamps to the maximum.
      dst[u] = !(raw > 0) ? 0 : raw >= 65535.0 ? 65535 : static_cast<std::uint16_t>(raw);
    }
  }
  return out;
}

DepthParams DepthParams::fromConfig(const Config& c) {
  DepthParams p;
  p.min_m = c.get<float>("depth.min_m");
  p.max_m = c.get<float>("depth.max_m");
  p.bilateral_radius_px = c.get<int>("depth.bilateral_radius_px");
  p.bilateral_sigma_px = c.get<float>("depth.bilateral_sigma_px");
  p.bilateral_sigma_m = c.get<float>("depth.bilateral_sigma_m");
  p.normal_max_depth_jump_m = c.get<float>("depth.normal_max_depth_jump_m");
  if (!(p.min_m >= 0) || !(p.max_m > p.min_m)) {
    throw UsageError("config: depth.min_m and depth.max_m must satisfy 0 <= min_m < max_m");
  }
  if (p.bilateral_radius_px < 0 || !(p.bilateral_sigma_px > 0) || !(p.bilateral_sigma_m > 0)) {
    throw UsageError("config: depth.bilateral_radius_px must be >= 0 and the sigmas > 0");
  }
  if (!(p.normal_max_depth_jump_m > 0)) throw UsageError("config: depth.normal_max_depth_jump_m must be > 0");
  return p;
}

}  // namespace simulcap
