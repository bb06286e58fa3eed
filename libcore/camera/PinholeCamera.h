#pragma once
/// @file PinholeCamera.h
/// @brief Pinhole intrinsics in OpenCV's camera frame (x right, y down, z forward, metres).
/// Pixel (u, v) has its centre at integer coordinates, so pixel (0, 0) covers [-0.5, 0.5]^2.

#include <Eigen/Core>

namespace simulcap {

struct PinholeCamera {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;

  /// @brief Pixel coordinates of camera-frame point @p p (z > 0 assumed).
  Eigen::Vector2f project(const Eigen::Vector3f& p) const {
    return {static_cast<float>(fx * p.x() / p.z() + cx),
            static_cast<float>(fy * p.y() / p.z() + cy)};
  }
  /// @brief Camera-frame point at pixel (u, v) with depth @p z along the optical axis.
  Eigen::Vector3f backProject(float u, float v, float z) const {
    return {static_cast<float>((u - cx) / fx * z), static_cast<float>((v - cy) / fy * z), z};
  }
  /// @brief True if pixel coordinates (u, v) fall inside the image.
  bool contains(float u, float v) const {
    return u >= -0.5f && v >= -0.5f && u < width - 0.5f && v < height - 0.5f;
  }
  /// @brief Empty string when the intrinsics are usable, else the problem.
  const char* problem() const {
    if (width <= 0 || height <= 0) return "width and height must be positive";
    if (!(fx > 0) || !(fy > 0)) return "fx and fy must be positive and finite";
    if (!(cx == cx) || !(cy == cy)) return "cx and cy must be finite";
    return "";
  }
};

}  // namespace simulcap
