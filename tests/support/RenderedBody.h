#pragma once
/// @brief A bare body rendered from a camera 2.5 m in front of it (world = floor frame, y
/// up, the body facing +z towards the camera at 1 m height): clean depth, and the same
/// through the Kinect sensor model (camera/SensorModel.h).

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "body/BodyMesh.h"
#include "body/BodyModel.h"
#include "camera/DepthImage.h"
#include "camera/SensorModel.h"
#include "render/Rasterizer.h"

namespace simulcap::test {

inline PinholeCamera kinectCamera() { return PinholeCamera{640, 480, 525, 525, 319.5, 239.5}; }

/// @brief world_to_main of a camera at (0, @p height, @p distance) looking along -z.
inline Eigen::Matrix4d frontCamera(double distance = 2.5, double height = 1.0) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(0, height, distance);
  return T;
}

/// @brief Depth (CV_32FC1 metres) of @p model at @p pose and @p shape seen by @p camera;
/// with @p noisy the sensor model's depth (seeded by @p seed), else the clean render.
inline cv::Mat renderBodyDepth(const BodyModel& model, const BodyPose& pose,
                               const Eigen::VectorXd& shape, const Eigen::Matrix4d& worldToMain,
                               bool noisy, unsigned seed = 1) {
  const PinholeCamera camera = kinectCamera();
  TriMesh mesh = transformMesh(posedBodyMesh(model, pose, shape), worldToMain.cast<float>());
  Rasterizer raster(camera);
  const RasterBuffers& b = raster.render(mesh);
  cv::Mat depth = b.depthMat();
  if (!noisy) return depth;
  cv::Mat normals(depth.size(), CV_32FC3, cv::Scalar(0, 0, 0));
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const int f = b.face_id[b.index(u, v)];
      if (f < 0) continue;
      const auto& face = mesh.faces[f];
      const Vec3f n = (mesh.vertices[face[1]] - mesh.vertices[face[0]])
                          .cross(mesh.vertices[face[2]] - mesh.vertices[face[0]]);
      normals.at<cv::Vec3f>(v, u) = cv::Vec3f(n.x(), n.y(), n.z());
    }
  SensorInput in;
  in.depth_m = depth;
  in.normals = normals;
  const SensorDepthFrame frame = simulateSensorDepth(in, camera, SensorParams{}, seed, 0);
  return depthToMetres(frame.depth_raw, SensorParams{}.depth_scale, 0.0f, 100.0f);  // millimetres
}

}  // namespace simulcap::test
