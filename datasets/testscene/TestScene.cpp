#include "testscene/TestScene.h"

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <random>

namespace simulcap {

namespace {

using Vec3 = Eigen::Vector3d;

struct Hit {
  double t = INFINITY;  ///< ray parameter (ray direction has z = 1, so t is the depth)
  Vec3 normal = Vec3::Zero();
  Vec3 albedo = Vec3::Zero();  ///< RGB in [0, 1]
  std::uint8_t label = 0;
};

struct Sphere {
  Vec3 center;
  double radius;
  Vec3 albedo;
  std::uint8_t label;
};

/// @brief The three spheres at time @p t seconds: a "torso" and "hips" pair swaying
/// sideways and a "head" bobbing above them, 2.2 m in front of the camera.
std::array<Sphere, 3> spheresAt(double t) {
  const double sway = 0.25 * std::sin(2.0 * M_PI * 0.4 * t);
  const double bob = 0.05 * std::sin(2.0 * M_PI * 1.1 * t);
  return {{{Vec3(sway, 0.05, 2.2), 0.30, Vec3(0.85, 0.15, 0.12), 1},
           {Vec3(0.6 * sway, 0.55, 2.25), 0.26, Vec3(0.15, 0.25, 0.75), 2},
           {Vec3(sway, -0.42 + bob, 2.2), 0.15, Vec3(0.90, 0.72, 0.60), 3}}};
}

void intersectSphere(const Vec3& dir, const Sphere& s, Hit& hit) {
  // |t d - c|^2 = r^2  =>  (d.d) t^2 - 2 (d.c) t + c.c - r^2 = 0
  const double a = dir.squaredNorm(), b = dir.dot(s.center);
  const double disc = b * b - a * (s.center.squaredNorm() - s.radius * s.radius);
  if (disc < 0) return;
  const double t = (b - std::sqrt(disc)) / a;
  if (t <= 0 || t >= hit.t) return;
  hit.t = t;
  hit.normal = (t * dir - s.center) / s.radius;
  hit.albedo = s.albedo;
  hit.label = s.label;
}

void intersectPlane(const Vec3& dir, const Vec3& n, double offset, const Vec3& albedo, Hit& hit,
                    bool checker) {
  // n.x = offset, x = t d
  const double dn = dir.dot(n);
  if (std::abs(dn) < 1e-9) return;
  const double t = offset / dn;
  if (t <= 0 || t >= hit.t) return;
  hit.t = t;
  hit.normal = dn < 0 ? n : Vec3(-n);
  hit.albedo = albedo;
  hit.label = 0;
  if (checker) {
    const Vec3 p = t * dir;
    const int cell = static_cast<int>(std::floor(p.x() / 0.5) + std::floor(p.z() / 0.5));
    if (cell & 1) hit.albedo *= 0.7;
  }
}

}  // namespace

TestSceneFrame renderTestSceneFrame(const TestSceneSpec& spec, int index, std::uint32_t seed) {
  const PinholeCamera& cam = spec.camera;
  TestSceneFrame f;
  f.depthMm = cv::Mat(cam.height, cam.width, CV_16UC1, cv::Scalar(0));
  f.color = cv::Mat(cam.height, cam.width, CV_8UC3, cv::Scalar(0, 0, 0));
  f.labels = cv::Mat(cam.height, cam.width, CV_8UC1, cv::Scalar(0));

  const auto spheres = spheresAt(index / spec.fps);
  const Vec3 light = Vec3(-0.4, -1.0, -0.6).normalized();  // towards the light
  const double cosLimit = std::cos(spec.maxIncidenceDeg * M_PI / 180.0);
  std::mt19937 rng(seed * 1000003u + static_cast<std::uint32_t>(index));
  std::normal_distribution<double> gauss(0.0, 1.0);

  for (int v = 0; v < cam.height; ++v) {
    auto* depthRow = f.depthMm.ptr<std::uint16_t>(v);
    auto* colorRow = f.color.ptr<cv::Vec3b>(v);
    auto* labelRow = f.labels.ptr<std::uint8_t>(v);
    for (int u = 0; u < cam.width; ++u) {
      const Vec3 dir((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
      Hit hit;
      intersectPlane(dir, Vec3(0, 1, 0), 0.95, Vec3(0.55, 0.55, 0.5), hit, true);   // floor
      intersectPlane(dir, Vec3(0, 0, 1), 4.0, Vec3(0.75, 0.75, 0.78), hit, false);  // wall
      for (const Sphere& s : spheres) intersectSphere(dir, s, hit);
      const double noiseDraw = gauss(rng);  // drawn for every pixel: stable sequence
      if (!std::isfinite(hit.t)) continue;

      const double shade = 0.35 + 0.65 * std::max(0.0, hit.normal.dot(light));
      const Vec3 rgb = (255.0 * shade * hit.albedo).cwiseMin(255.0);
      colorRow[u] =
          cv::Vec3b(static_cast<std::uint8_t>(rgb.z()), static_cast<std::uint8_t>(rgb.y()),
                    static_cast<std::uint8_t>(rgb.x()));
      labelRow[u] = hit.label;

      const double cosIncidence = std::abs(hit.normal.dot(dir.normalized()));
      if (cosIncidence < cosLimit) continue;  // grazing: the sensor returns nothing
      double z = hit.t;
      if (spec.noise) z += (0.0012 + 0.0019 * (z - 0.4) * (z - 0.4)) * noiseDraw;
      depthRow[u] = static_cast<std::uint16_t>(std::clamp(std::lround(z * 1000.0), 0L, 65535L));
    }
  }
  return f;
}

}  // namespace simulcap
