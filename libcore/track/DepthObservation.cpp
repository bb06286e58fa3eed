#include "track/DepthObservation.h"

#include <stdexcept>

#include "camera/DepthFilter.h"
#include "camera/PointCloud.h"

namespace simulcap {

Eigen::Vector3d DepthObservation::cameraCentre() const {
  const Eigen::Matrix3d R = worldToMain.topLeftCorner<3, 3>();
  return -R.transpose() * worldToMain.topRightCorner<3, 1>();
}

DepthObservation makeDepthObservation(const cv::Mat& depthM, const cv::Mat& mask,
                                      const PinholeCamera& camera,
                                      const Eigen::Matrix4d& worldToMain,
                                      const DepthParams& params, bool filter) {
  if (depthM.type() != CV_32FC1 || depthM.cols != camera.width || depthM.rows != camera.height) {
    throw std::invalid_argument("makeDepthObservation: depth must be CV_32FC1 of the camera's size");
  }
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != depthM.size())) {
    throw std::invalid_argument("makeDepthObservation: mask must be CV_8UC1 of the depth's size");
  }
  cv::Mat kept(depthM.size(), CV_32FC1, cv::Scalar(0));
  for (int v = 0; v < depthM.rows; ++v) {
    const float* z = depthM.ptr<float>(v);
    const std::uint8_t* m = mask.empty() ? nullptr : mask.ptr<std::uint8_t>(v);
    float* k = kept.ptr<float>(v);
    for (int u = 0; u < depthM.cols; ++u) {
      if ((!m || m[u]) && z[u] >= params.min_m && z[u] <= params.max_m) k[u] = z[u];
    }
  }
  // Normals from the bilateral-filtered depth (a 1 cm axial noise at 2.5 m over 5 mm pixels
  // would leave them meaningless), points from the unfiltered depth: the noise is zero-mean
  // and averages out over the pairs, while filtering moves curved surfaces (measured on a
  // clean render of the body: point-to-plane RMS at the true pose 0.4 mm unfiltered, 2.7 mm
  // filtered).
  const cv::Mat smooth = filter ? bilateralFilterDepth(kept, params) : kept;
  const PointCloud cloud = depthToPointCloud(smooth, camera, params);

  DepthObservation obs;
  obs.camera = camera;
  obs.worldToMain = worldToMain;
  const std::size_t n = static_cast<std::size_t>(camera.width) * camera.height;
  obs.points.assign(n, Eigen::Vector3f::Zero());
  obs.normals.assign(n, Eigen::Vector3f::Zero());
  obs.smoothPoints.assign(n, Eigen::Vector3f::Zero());
  obs.depth.assign(n, 0.0f);
  const Eigen::Matrix3f Rt = worldToMain.topLeftCorner<3, 3>().transpose().cast<float>();
  const Eigen::Vector3f t = worldToMain.topRightCorner<3, 1>().cast<float>();
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const int px = cloud.pixels[i];
    const float z = kept.ptr<float>()[px];
    if (!(z > 0.0f)) continue;
    const Eigen::Vector3f p = camera.backProject(float(px % camera.width), float(px / camera.width), z);
    obs.points[px] = Rt * (p - t);
    obs.normals[px] = Rt * cloud.normals[i];
    obs.smoothPoints[px] = Rt * (cloud.points[i] - t);
    obs.depth[px] = z;
    ++obs.pointCount;
  }
  return obs;
}

}  // namespace simulcap
