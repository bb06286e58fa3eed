#include "camera/PointCloud.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace simulcap {

namespace {

/// Tangent along one image axis at the centre pixel from its two neighbours' points:
/// central difference if both are usable, else one-sided. False if neither is usable.
inline bool tangent(const Eigen::Vector3f& centre, const Eigen::Vector3f& minus, bool minus_ok,
                    const Eigen::Vector3f& plus, bool plus_ok, Eigen::Vector3f& t) {
  if (minus_ok && plus_ok) {
    t = plus - minus;
  } else if (plus_ok) {
    t = plus - centre;
  } else if (minus_ok) {
    t = centre - minus;
  } else {
    return false;
  }
  return true;
}

/// Dense pass: normal of every pixel, or NaN in x where there is none. The tangents use
/// per-column / per-row tables of the normalised coordinates (u - cx) / fx, (v - cy) / fy
/// instead of PinholeCamera::backProject's divisions (5 back-projections per pixel).
void denseNormals(const cv::Mat& depth, const PinholeCamera& cam, float max_jump,
                  std::vector<Eigen::Vector3f>& normals, std::vector<std::size_t>& row_count) {
  const int w = depth.cols, h = depth.rows;
  normals.resize(static_cast<std::size_t>(w) * h);
  row_count.assign(h, 0);
  std::vector<float> xn(w + 2), yn(h + 2);  // index u + 1 for u in [-1, w]
  for (int u = -1; u <= w; ++u) xn[u + 1] = static_cast<float>((u - cam.cx) / cam.fx);
  for (int v = -1; v <= h; ++v) yn[v + 1] = static_cast<float>((v - cam.cy) / cam.fy);
  auto point = [&](int u, int v, float z) {
    return Eigen::Vector3f(xn[u + 1] * z, yn[v + 1] * z, z);
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      const float* row = depth.ptr<float>(v);
      const float* up = v > 0 ? depth.ptr<float>(v - 1) : nullptr;
      const float* down = v + 1 < h ? depth.ptr<float>(v + 1) : nullptr;
      Eigen::Vector3f* out = normals.data() + static_cast<std::size_t>(v) * w;
      std::size_t count = 0;
      for (int u = 0; u < w; ++u) {
        out[u] = Eigen::Vector3f(nan, nan, nan);
        const float z = row[u];
        if (!(z > 0)) continue;
        auto usable = [&](float zn) { return zn > 0 && std::abs(zn - z) <= max_jump; };
        const float zl = u > 0 ? row[u - 1] : 0.f, zr = u + 1 < w ? row[u + 1] : 0.f;
        const float zu = up ? up[u] : 0.f, zd = down ? down[u] : 0.f;
        const Eigen::Vector3f p = point(u, v, z);
        Eigen::Vector3f du, dv;
        if (!tangent(p, point(u - 1, v, zl), usable(zl), point(u + 1, v, zr), usable(zr), du) ||
            !tangent(p, point(u, v - 1, zu), usable(zu), point(u, v + 1, zd), usable(zd), dv)) {
          continue;
        }
        Eigen::Vector3f n = dv.cross(du);
        const float len = n.norm();
        if (!(len > 0)) continue;
        n /= len;
        if (n.dot(p) > 0) n = -n;
        out[u] = n;
        ++count;
      }
      row_count[v] = count;
    }
  });
}

}  // namespace

void depthToPointCloud(const cv::Mat& depth_m, const PinholeCamera& camera,
                       const DepthParams& params, PointCloud& out) {
  if (depth_m.type() != CV_32FC1)
    throw std::invalid_argument("depthToPointCloud: depth must be CV_32FC1");
  if (depth_m.cols != camera.width || depth_m.rows != camera.height) {
    throw std::invalid_argument("depthToPointCloud: depth size differs from the camera's");
  }
  std::vector<Eigen::Vector3f> dense;
  std::vector<std::size_t> offset;
  denseNormals(depth_m, camera, params.normal_max_depth_jump_m, dense, offset);
  // Row offsets by an exclusive prefix sum: every row writes its own slice, so the result
  // is in row-major order whatever the thread count.
  std::size_t total = 0;
  for (std::size_t& o : offset) total += std::exchange(o, total);
  out.points.resize(total);
  out.normals.resize(total);
  out.pixels.resize(total);
  const int w = depth_m.cols;
  tbb::parallel_for(tbb::blocked_range<int>(0, depth_m.rows),
                    [&](const tbb::blocked_range<int>& rows) {
                      for (int v = rows.begin(); v != rows.end(); ++v) {
                        const float* row = depth_m.ptr<float>(v);
                        std::size_t k = offset[v];
                        for (int u = 0; u < w; ++u) {
                          const std::int32_t i = v * w + u;
                          if (std::isnan(dense[i].x())) continue;
                          out.points[k] = camera.backProject(float(u), float(v), row[u]);
                          out.normals[k] = dense[i];
                          out.pixels[k++] = i;
                        }
                      }
                    });
}

PointCloud depthToPointCloud(const cv::Mat& depth_m, const PinholeCamera& camera,
                             const DepthParams& params) {
  PointCloud cloud;
  depthToPointCloud(depth_m, camera, params, cloud);
  return cloud;
}

cv::Mat normalMap(const cv::Mat& depth_m, const PinholeCamera& camera, const DepthParams& params) {
  PointCloud cloud;
  depthToPointCloud(depth_m, camera, params, cloud);
  cv::Mat img(depth_m.size(), CV_32FC3, cv::Scalar::all(0));
  auto* px = img.ptr<cv::Vec3f>(0);
  for (std::size_t k = 0; k < cloud.size(); ++k) {
    px[cloud.pixels[k]] = cv::Vec3f(cloud.normals[k].x(), cloud.normals[k].y(), cloud.normals[k].z());
  }
  return img;
}

cv::Mat normalPreview(const cv::Mat& depth_m, const PinholeCamera& camera,
                      const DepthParams& params) {
  PointCloud cloud;
  depthToPointCloud(depth_m, camera, params, cloud);
  cv::Mat img(depth_m.size(), CV_8UC3, cv::Scalar::all(0));
  auto* px = img.ptr<cv::Vec3b>(0);
  for (std::size_t k = 0; k < cloud.size(); ++k) {
    const Eigen::Vector3f c = 127.5f * (cloud.normals[k] + Eigen::Vector3f::Ones());
    px[cloud.pixels[k]] =
        cv::Vec3b(cv::saturate_cast<uchar>(c.z()), cv::saturate_cast<uchar>(c.y()),
                  cv::saturate_cast<uchar>(c.x()));
  }
  return img;
}

}  // namespace simulcap
