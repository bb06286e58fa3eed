#include "render/MeshPreview.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "render/Rasterizer.h"

namespace simulcap {

namespace {

/// @brief Fallback colour of mesh k without vertex colours (BGR): grey, red, blue, ...
Eigen::Vector3f paletteColor(int k) {
  static const Eigen::Vector3f kPalette[] = {{200, 200, 200}, {60, 60, 220},  {220, 120, 60},
                                             {90, 200, 90},   {60, 200, 220}, {200, 90, 200}};
  return kPalette[k % 6];
}

}  // namespace

std::vector<Rgb8> valueColors(const std::vector<float>& values, float lo, float hi) {
  cv::Mat ramp(256, 1, CV_8UC1);
  for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(i) = static_cast<std::uint8_t>(i);
  cv::Mat bgr;
  cv::applyColorMap(ramp, bgr, cv::COLORMAP_TURBO);
  std::vector<Rgb8> out(values.size());
  const float span = hi > lo ? hi - lo : 1.0f;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (std::isnan(values[i])) {
      out[i] = Rgb8(128, 128, 128);
      continue;
    }
    const float t = std::clamp((values[i] - lo) / span, 0.0f, 1.0f);
    const cv::Vec3b c = bgr.at<cv::Vec3b>(static_cast<int>(std::lround(255.0f * t)));
    out[i] = Rgb8(c[2], c[1], c[0]);
  }
  return out;
}

cv::Mat renderMeshPreview(const std::vector<const TriMesh*>& meshes,
                          const MeshPreviewOptions& options) {
  const int views = std::max(1, options.views);
  cv::Mat sheet(options.height, options.width * views, CV_8UC3, cv::Scalar(40, 40, 40));

  Vec3f lo = Vec3f::Constant(INFINITY), hi = Vec3f::Constant(-INFINITY);
  for (const TriMesh* m : meshes) {
    for (const Vec3f& v : m->vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
  }
  if (!(lo.array() <= hi.array()).all()) return sheet;  // nothing to draw
  if ((options.frameMin.array() <= options.frameMax.array()).all()) {
    lo = options.frameMin;
    hi = options.frameMax;
  }
  const Vec3f center = 0.5f * (lo + hi);
  const Vec3f half = (0.5f * (hi - lo)).cwiseMax(1e-3f);

  PinholeCamera cam;
  cam.width = options.width;
  cam.height = options.height;
  cam.fx = cam.fy = 1.2 * options.height;
  cam.cx = (options.width - 1) / 2.0;
  cam.cy = (options.height - 1) / 2.0;
  // One distance for all views (a steady turntable): the box's horizontal half-extent in
  // any view is at most r_h = |(hx, hz)|, its vertical one hy; both fit in 90% of the
  // image, measured at the box's near side (distance - r_h).
  const double rh = std::hypot(half.x(), half.z()), rv = half.y();
  const float distance = static_cast<float>(
      std::max(rh * cam.fx / (0.45 * options.width), rv * cam.fy / (0.45 * options.height)) + rh);

  Rasterizer raster(cam);
  for (int view = 0; view < views; ++view) {
    const float angle = 2.0f * static_cast<float>(M_PI) * view / views;
    // p_cam = R^T (p - c) + (0, 0, d): the camera orbits about the vertical (y) axis.
    const Eigen::Matrix3f R = Eigen::AngleAxisf(angle, Vec3f::UnitY()).toRotationMatrix();
    Eigen::Matrix4f worldToCamera = Eigen::Matrix4f::Identity();
    worldToCamera.topLeftCorner<3, 3>() = R.transpose();
    worldToCamera.topRightCorner<3, 1>() = -R.transpose() * center + Vec3f(0, 0, distance);
    const RasterBuffers& buf = raster.render(meshes, worldToCamera);

    cv::Mat tile = sheet.colRange(view * options.width, (view + 1) * options.width);
    for (int v = 0; v < cam.height; ++v) {
      auto* row = tile.ptr<cv::Vec3b>(v);
      for (int u = 0; u < cam.width; ++u) {
        const std::size_t i = buf.index(u, v);
        if (buf.face_id[i] < 0) continue;
        const TriMesh& m = *meshes[buf.layer_id[i]];
        const Vec3i& f = m.faces[buf.face_id[i]];
        const Vec3f a = m.vertices[f[0]], b = m.vertices[f[1]], c = m.vertices[f[2]];
        const Vec3f n = R.transpose() * (b - a).cross(c - a).normalized();
        const Vec3f ray = cam.backProject(u, v, 1.0f).normalized();
        const float shade = 0.25f + 0.75f * std::abs(n.dot(ray));  // two-sided headlight
        Eigen::Vector3f color = paletteColor(buf.layer_id[i]);
        if (m.hasColors()) {
          const Eigen::Vector3f& w = buf.bary[i];
          Eigen::Vector3f rgb = Eigen::Vector3f::Zero();
          for (int k = 0; k < 3; ++k) rgb += w[k] * m.colors[f[k]].cast<float>();
          color = {rgb.z(), rgb.y(), rgb.x()};
        }
        const Eigen::Vector3f out = (shade * color).cwiseMin(255.0f);
        row[u] = cv::Vec3b(static_cast<uchar>(out.x()), static_cast<uchar>(out.y()),
                           static_cast<uchar>(out.z()));
      }
    }
  }
  return sheet;
}

}  // namespace simulcap
