#pragma once
/// @brief A ray-cast depth scene with exact depth for the floor and person-mask kernels: a
/// camera 1 m above a floor (world y up, floor y = 0), pitched down, a wall facing it on a
/// 0.1 m plinth gap, a standing cylinder (the person) with a thinner one half hidden
/// behind it (the far arm) and a small post to the side.

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "camera/PinholeCamera.h"
#include "scene/WorldFrame.h"

namespace simulcap::test {

struct Cylinder {
  double x, z, radius, height;  ///< world: vertical axis through (x, 0, z)
  int id;
};

/// @brief The scene rendered at construction (depth, ids, heights of the hits).
struct Scene {
  PinholeCamera camera{640, 480, 525, 525, 319.5, 239.5};
  Eigen::Matrix3d camToWorld;                // R_wc
  Eigen::Vector3d centre{0, 1.0, 0};         // camera centre, world (y up, floor y = 0)
  double wallZ = -5.5;                       // wall plane z = wallZ, facing the camera
  std::vector<Cylinder> cylinders{{0.0, -2.5, 0.2, 1.6, 1}, {0.28, -2.95, 0.08, 1.2, 2},
                                  {1.6, -3.2, 0.1, 0.5, 3}};
  cv::Mat depth, ids, height;  ///< metres; 0 floor, 1..3 cylinders, 4 wall; world y of the hit

  explicit Scene(double pitchDeg = -10.0, double rollDeg = 0.0, bool withCylinders = true) {
    if (!withCylinders) cylinders.clear();
    camToWorld = Eigen::Vector3d(1, -1, -1).asDiagonal() *
                 Eigen::AngleAxisd(pitchDeg * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                 Eigen::AngleAxisd(rollDeg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    depth = cv::Mat(480, 640, CV_32FC1, cv::Scalar(0));
    ids = cv::Mat(480, 640, CV_8UC1, cv::Scalar(255));
    height = cv::Mat(480, 640, CV_32FC1, cv::Scalar(0));
    for (int v = 0; v < 480; ++v)
      for (int u = 0; u < 640; ++u) cast(u, v);
  }

  FloorPlane trueFloor() const {
    FloorPlane f;
    f.normal = camToWorld.transpose() * Eigen::Vector3d::UnitY();
    f.offset = centre.y();
    return f;
  }

 private:
  void cast(int u, int v) {
    const Eigen::Vector3d r((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0);
    const Eigen::Vector3d d = camToWorld * r;  // p(s) = centre + s d, camera depth = s
    double best = std::numeric_limits<double>::infinity();
    int id = 255;
    auto offer = [&](double s, int what) {
      if (s > 1e-6 && s < best) {
        best = s;
        id = what;
      }
    };
    if (d.y() < 0) offer(-centre.y() / d.y(), 0);
    if (d.z() < 0) {  // the wall stands on a 0.1 m plinth gap, so no floor point is on it
      const double s = (wallZ - centre.z()) / d.z();
      if (centre.y() + s * d.y() > 0.1) offer(s, 4);
    }
    for (const Cylinder& c : cylinders) {
      const double ox = centre.x() - c.x, oz = centre.z() - c.z;
      const double a = d.x() * d.x() + d.z() * d.z(), b = 2 * (ox * d.x() + oz * d.z());
      const double disc = b * b - 4 * a * (ox * ox + oz * oz - c.radius * c.radius);
      if (disc < 0) continue;
      const double s = (-b - std::sqrt(disc)) / (2 * a);
      const double y = centre.y() + s * d.y();
      if (y >= 0 && y <= c.height) offer(s, c.id);
    }
    if (id == 255) return;
    depth.at<float>(v, u) = static_cast<float>(best);
    ids.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(id);
    height.at<float>(v, u) = static_cast<float>(centre.y() + best * d.y());
  }
};

}  // namespace simulcap::test
