#include "volume/ClothMotion.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <tbb/parallel_for.h>

namespace simulcap {

namespace {

/// @brief computeVertexNormals of a copy of @p m (the frames are given const).
std::vector<Vec3f> normalsOf(const TriMesh& m) {
  TriMesh copy;
  copy.vertices = m.vertices, copy.faces = m.faces;
  computeVertexNormals(copy);
  return copy.normals;
}

double quantileOf(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

}  // namespace

ClothMotionStats measureClothMotion(const std::vector<TriMesh>& frames, const TriMesh& body,
                                    const std::vector<PointSkin>& bodySkins,
                                    const std::vector<std::vector<Eigen::Matrix<double, 3, 4>>>& warps,
                                    double toleranceM, double maxIncidenceDeg) {
  if (frames.empty() || warps.size() != frames.size() || bodySkins.size() != body.vertices.size()) {
    throw std::invalid_argument("measureClothMotion: frames, warps and skins differ in size");
  }
  const TriMesh& first = frames.front();
  const std::size_t n = first.vertices.size();
  for (const TriMesh& m : frames)
    if (m.vertices.size() != n) throw std::invalid_argument("measureClothMotion: garment frames of another topology");
  // Each garment vertex skinned like its nearest body vertex (brute force: a few thousand
  // by a few thousand, once).
  std::vector<int> nearest(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    float best = std::numeric_limits<float>::max();
    for (std::size_t j = 0; j < body.vertices.size(); ++j) {
      const float d = (body.vertices[j] - first.vertices[i]).squaredNorm();
      if (d < best) best = d, nearest[i] = static_cast<int>(j);
    }
  });
  const double cosLimit = std::cos(maxIncidenceDeg * M_PI / 180.0);
  auto facing = [&](const Vec3f& p, const Vec3f& normal) { return normal.dot(-p.normalized()) > cosLimit; };
  ClothMotionStats s;
  s.vertices = static_cast<int>(n);
  std::vector<char> seenAtFirst(n);
  const std::vector<Vec3f> n0 = normalsOf(first);
  for (std::size_t i = 0; i < n; ++i) seenAtFirst[i] = facing(first.vertices[i], n0[i]);
  std::vector<float> firstView(n, -1.0f), bestView(n, std::numeric_limits<float>::max());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const std::vector<Vec3f> nt = normalsOf(frames[f]);
    std::vector<double> offsets;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3f& live = frames[f].vertices[i];
      if (!facing(live, nt[i])) continue;
      const PointSkin& skin = bodySkins[nearest[i]];
      const Eigen::Vector4d x(first.vertices[i].x(), first.vertices[i].y(), first.vertices[i].z(), 1.0);
      Eigen::Vector3d predicted = Eigen::Vector3d::Zero();
      for (int k = 0; k < 4; ++k) predicted += skin.weights[k] * (warps[f][skin.joints[k]] * x);
      const float offset = static_cast<float>(std::abs((live.cast<double>() - predicted).dot(nt[i].cast<double>())));
      offsets.push_back(1e3 * offset);
      if (firstView[i] < 0) firstView[i] = offset;
      bestView[i] = std::min(bestView[i], offset);
    }
    s.medianMm.push_back(quantileOf(offsets, 0.5));
    s.p90Mm.push_back(quantileOf(offsets, 0.9));
  }
  int firstWithin = 0, bestWithin = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (seenAtFirst[i]) {
      ++s.seenFirst;
    } else if (firstView[i] >= 0) {
      ++s.seenLater;
      firstWithin += firstView[i] < toleranceM;
      bestWithin += bestView[i] < toleranceM;
    }
  }
  if (s.seenLater > 0) {
    s.laterFirstViewWithin = static_cast<double>(firstWithin) / s.seenLater;
    s.laterBestViewWithin = static_cast<double>(bestWithin) / s.seenLater;
  }
  return s;
}

}  // namespace simulcap
