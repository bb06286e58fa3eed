#include "scene/FloorDetection.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "base/Error.h"
#include "config/Config.h"

namespace simulcap {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// @brief The points of the pixels of every @p step-th row and column with depth in range.
std::vector<Eigen::Vector3d> depthPoints(const cv::Mat& depthM, const PinholeCamera& camera,
                                         const FloorParams& p, int step) {
  std::vector<Eigen::Vector3d> points;
  for (int v = 0; v < depthM.rows; v += step) {
    const float* row = depthM.ptr<float>(v);
    for (int u = 0; u < depthM.cols; u += step) {
      const float z = row[u];
      if (z >= p.minDepthM && z <= p.maxDepthM) {
        points.push_back(camera.backProject(float(u), float(v), z).cast<double>());
      }
    }
  }
  return points;
}

/// @brief The plane through @p a, @p b, @p c with its normal oriented up (towards the
/// camera's -y), or false when degenerate.
bool planeThrough(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                  FloorPlane& out) {
  Eigen::Vector3d n = (b - a).cross(c - a);
  const double len = n.norm();
  if (!(len > 1e-12)) return false;
  n /= len;
  if (n.y() > 0) n = -n;
  out.normal = n;
  out.offset = -n.dot(a);
  return true;
}

/// @brief Least-squares plane of the points within @p threshold of @p plane (kept
/// oriented like it); false when fewer than 3 points qualify.
bool refine(const std::vector<Eigen::Vector3d>& points, double threshold, FloorPlane& plane) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  long count = 0;
  for (const Eigen::Vector3d& p : points) {
    if (std::abs(plane.height(p)) < threshold) {
      sum += p;
      ++count;
    }
  }
  if (count < 3) return false;
  const Eigen::Vector3d mean = sum / double(count);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) {
    if (std::abs(plane.height(p)) < threshold) cov += (p - mean) * (p - mean).transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d n = eig.eigenvectors().col(0);  // smallest eigenvalue first
  if (n.dot(plane.normal) < 0) n = -n;
  plane.normal = n.normalized();
  plane.offset = -plane.normal.dot(mean);
  return true;
}

}  // namespace

FloorParams FloorParams::fromConfig(const Config& config) {
  FloorParams p;
  p.minDepthM = config.get<float>("depth.min_m");
  p.maxDepthM = config.get<float>("depth.max_m");
  p.maxTiltDeg = config.get<double>("floor.max_tilt_deg");
  p.sampleStepPx = config.get<int>("floor.sample_step_px");
  p.iterations = config.get<int>("floor.ransac_iterations");
  p.inlierM = config.get<double>("floor.inlier_m");
  p.refineInlierM = config.get<double>("floor.refine_inlier_m");
  p.refineIterations = config.get<int>("floor.refine_iterations");
  p.minInliers = config.get<int>("floor.min_inliers");
  p.seed = static_cast<unsigned>(config.get<int>("floor.seed"));
  const std::string problem = p.validate();
  if (!problem.empty()) throw UsageError("config: " + problem);
  return p;
}

std::string FloorParams::validate() const {
  if (!(minDepthM >= 0) || !(maxDepthM > minDepthM) || !std::isfinite(maxDepthM)) {
    return "depth.min_m and depth.max_m must satisfy 0 <= min_m < max_m";
  }
  if (!(maxTiltDeg > 0 && maxTiltDeg < 90)) return "floor.max_tilt_deg must lie in (0, 90)";
  if (sampleStepPx < 1) return "floor.sample_step_px must be >= 1";
  if (iterations < 1) return "floor.ransac_iterations must be >= 1";
  if (!(inlierM > 0) || !std::isfinite(inlierM)) return "floor.inlier_m must be > 0";
  if (!(refineInlierM > 0) || !std::isfinite(refineInlierM)) {
    return "floor.refine_inlier_m must be > 0";
  }
  if (refineIterations < 0) return "floor.refine_iterations must be >= 0";
  if (minInliers < 3) return "floor.min_inliers must be >= 3";
  return "";
}

FloorFit detectFloor(const cv::Mat& depthM, const PinholeCamera& camera, const FloorParams& p) {
  if (depthM.type() != CV_32FC1 || depthM.cols != camera.width || depthM.rows != camera.height) {
    throw std::invalid_argument("detectFloor: the depth must be CV_32FC1 metres of the "
                                "camera's size");
  }
  if (const std::string problem = p.validate(); !problem.empty()) {
    throw std::invalid_argument("detectFloor: " + problem);
  }
  const std::vector<Eigen::Vector3d> samples = depthPoints(depthM, camera, p, p.sampleStepPx);
  const double minUpCos = std::cos(p.maxTiltDeg * kPi / 180.0);
  std::mt19937 rng(p.seed);  // mt19937's sequence is fixed by the standard
  FloorPlane best;
  long bestCount = -1;
  const auto n = static_cast<std::uint32_t>(samples.size());
  for (int it = 0; it < p.iterations && n >= 3; ++it) {
    const std::uint32_t i = rng() % n, j = rng() % n, k = rng() % n;
    FloorPlane h;
    if (i == j || j == k || i == k || !planeThrough(samples[i], samples[j], samples[k], h)) continue;
    if (-h.normal.y() < minUpCos || !(h.offset > 0)) continue;  // too steep, or above the camera
    long count = 0;
    for (const Eigen::Vector3d& q : samples) count += std::abs(h.height(q)) < p.inlierM;
    if (count > bestCount) {
      bestCount = count;
      best = h;
    }
  }
  if (bestCount < 3) {
    throw std::runtime_error("no floor: no plane within " + std::to_string(p.maxTiltDeg) +
                             " degrees of the camera's -y passes below the camera through "
                             "the depth in range");
  }
  const std::vector<Eigen::Vector3d> all = depthPoints(depthM, camera, p, 1);
  FloorPlane plane = best;
  if (!refine(all, p.inlierM, plane)) plane = best;
  for (int r = 0; r < p.refineIterations; ++r) {
    if (!refine(all, p.refineInlierM, plane)) break;
  }
  FloorFit fit;
  fit.plane = plane;
  double sq = 0;
  for (const Eigen::Vector3d& q : all) {
    const double h = plane.height(q);
    if (std::abs(h) < p.refineInlierM) {
      ++fit.inliers;
      sq += h * h;
    }
  }
  fit.rmsM = fit.inliers ? std::sqrt(sq / fit.inliers) : 0.0;
  if (fit.inliers < p.minInliers || -plane.normal.y() < minUpCos) {
    throw std::runtime_error("no floor: the best near-horizontal plane has " +
                             std::to_string(fit.inliers) + " depth points within " +
                             std::to_string(p.refineInlierM) + " m (floor.min_inliers = " +
                             std::to_string(p.minInliers) + ")");
  }
  return fit;
}

}  // namespace simulcap
