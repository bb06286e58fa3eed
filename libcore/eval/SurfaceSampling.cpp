#include "eval/SurfaceSampling.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "eval/InputChecks.h"

namespace simulcap {
namespace {

/// Uniform double in [0, 1) from two 32-bit draws (27 + 26 bits, as genrand_res53).
double uniform01(std::mt19937& rng) {
  const std::uint32_t a = rng() >> 5, b = rng() >> 6;
  return (a * 67108864.0 + b) * (1.0 / 9007199254740992.0);
}

double faceArea(const TriMesh& mesh, const Vec3i& f) {
  const Eigen::Vector3d a = mesh.vertices[f[0]].cast<double>();
  const Eigen::Vector3d b = mesh.vertices[f[1]].cast<double>();
  const Eigen::Vector3d c = mesh.vertices[f[2]].cast<double>();
  return 0.5 * (b - a).cross(c - a).norm();
}

}  // namespace

double surfaceArea(const TriMesh& mesh) {
  double area = 0;
  for (const Vec3i& f : mesh.faces) area += faceArea(mesh, f);
  return area;
}

SurfaceSamples sampleSurface(const TriMesh& mesh, std::size_t count, std::uint32_t seed) {
  eval_detail::requireMesh(mesh, "sampleSurface");
  // cdf[i] = total area of faces 0..i.
  std::vector<double> cdf(mesh.faces.size());
  double total = 0;
  for (std::size_t i = 0; i < mesh.faces.size(); ++i)
    cdf[i] = total += faceArea(mesh, mesh.faces[i]);
  if (!(total > 0)) throw std::invalid_argument("sampleSurface: mesh has zero area");

  std::mt19937 rng(seed);
  SurfaceSamples out;
  out.points.reserve(count);
  out.faces.reserve(count);
  for (std::size_t n = 0; n < count; ++n) {
    // First face whose cumulative area exceeds u * total: zero-area faces are never chosen.
    const double u = uniform01(rng) * total;
    auto it = std::upper_bound(cdf.begin(), cdf.end(), u);
    // u rounded up to total: the first face that reaches the total (positive area).
    if (it == cdf.end()) it = std::lower_bound(cdf.begin(), cdf.end(), total);
    const std::size_t i = std::size_t(it - cdf.begin());
    const Vec3i& f = mesh.faces[i];
    const double s = std::sqrt(uniform01(rng)), r2 = uniform01(rng);
    const Eigen::Vector3d p = (1 - s) * mesh.vertices[f[0]].cast<double>() +
                              s * (1 - r2) * mesh.vertices[f[1]].cast<double>() +
                              s * r2 * mesh.vertices[f[2]].cast<double>();
    out.points.push_back(p.cast<float>());
    out.faces.push_back(int(i));
  }
  return out;
}

}  // namespace simulcap
