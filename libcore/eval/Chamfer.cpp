#include "eval/Chamfer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "eval/InputChecks.h"
#include "eval/PointToMesh.h"
#include "eval/SurfaceSampling.h"

namespace simulcap {
namespace {

void requireQ(double q, const char* function) {
  if (!(q >= 0 && q <= 100)) {
    throw std::invalid_argument(std::string(function) + ": percentile must lie in [0, 100]");
  }
}

std::vector<Vec3f> samplesOf(const TriMesh& mesh, const ChamferOptions& options,
                             std::uint32_t seed) {
  if (options.samples == 0) throw std::invalid_argument("chamfer: options.samples must be > 0");
  return sampleSurface(mesh, options.samples, seed).points;
}

}  // namespace

double percentile(std::vector<float> values, double q) {
  requireQ(q, "percentile");
  if (values.empty()) throw std::invalid_argument("percentile: no values");
  for (float v : values) {
    if (!std::isfinite(v)) throw std::invalid_argument("percentile: non-finite value");
  }
  std::sort(values.begin(), values.end());
  const double h = double(values.size() - 1) * q / 100.0;
  const std::size_t lo = std::size_t(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (h - double(lo)) * (double(values[hi]) - double(values[lo]));
}

DistanceStats distanceStats(const std::vector<float>& distances, double percentile_q) {
  requireQ(percentile_q, "distanceStats");
  if (distances.empty()) throw std::invalid_argument("distanceStats: no distances");
  DistanceStats s;
  double sum = 0, sum2 = 0;
  for (float d : distances) {
    if (!(d >= 0) || !std::isfinite(d)) {
      throw std::invalid_argument("distanceStats: distances must be finite and >= 0");
    }
    sum += d;
    sum2 += double(d) * d;
    s.max = std::max(s.max, double(d));
  }
  const double n = double(distances.size());
  s.count = distances.size();
  s.mean = sum / n;
  s.rms = std::sqrt(sum2 / n);
  s.percentile_q = percentile_q;
  s.percentile = percentile(distances, percentile_q);
  return s;
}

ChamferResult chamferFromDistances(const std::vector<float>& a_to_b,
                                   const std::vector<float>& b_to_a, double percentile_q) {
  ChamferResult r;
  r.a_to_b = distanceStats(a_to_b, percentile_q);
  r.b_to_a = distanceStats(b_to_a, percentile_q);
  r.chamfer = 0.5 * (r.a_to_b.mean + r.b_to_a.mean);
  r.rms = std::sqrt(0.5 * (r.a_to_b.rms * r.a_to_b.rms + r.b_to_a.rms * r.b_to_a.rms));
  r.percentile = std::max(r.a_to_b.percentile, r.b_to_a.percentile);
  r.hausdorff = std::max(r.a_to_b.max, r.b_to_a.max);
  return r;
}

ChamferResult chamfer(const TriMesh& a, const TriMesh& b, const ChamferOptions& options) {
  requireQ(options.percentile, "chamfer");
  const PointToMesh to_a(a), to_b(b);
  return chamferFromDistances(to_b.distances(samplesOf(a, options, options.seed)),
                              to_a.distances(samplesOf(b, options, options.seed + 1)),
                              options.percentile);
}

ChamferResult chamfer(const std::vector<Vec3f>& a, const TriMesh& b,
                      const ChamferOptions& options) {
  requireQ(options.percentile, "chamfer");
  const PointToPointSet to_a(a);
  const PointToMesh to_b(b);
  return chamferFromDistances(to_b.distances(a),
                              to_a.distances(samplesOf(b, options, options.seed + 1)),
                              options.percentile);
}

ChamferResult chamfer(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b,
                      const ChamferOptions& options) {
  requireQ(options.percentile, "chamfer");
  const PointToPointSet to_a(a), to_b(b);
  return chamferFromDistances(to_b.distances(a), to_a.distances(b), options.percentile);
}

ChamferResult chamferSamples(const std::vector<Vec3f>& a_samples, const TriMesh& mesh_a,
                             const std::vector<Vec3f>& b_samples, const TriMesh& mesh_b,
                             double percentile_q) {
  requireQ(percentile_q, "chamferSamples");
  eval_detail::requirePoints(a_samples, "chamferSamples", "sample of A");
  eval_detail::requirePoints(b_samples, "chamferSamples", "sample of B");
  const PointToMesh to_a(mesh_a), to_b(mesh_b);
  return chamferFromDistances(to_b.distances(a_samples), to_a.distances(b_samples), percentile_q);
}

}  // namespace simulcap
