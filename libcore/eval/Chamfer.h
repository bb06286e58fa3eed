#pragma once
/// @file Chamfer.h
/// @brief Symmetric surface distances (chamfer, RMS, percentile, Hausdorff) between two
/// surfaces given as meshes or point sets.
///
/// With samples a_i of surface A (n_A of them) and b_j of surface B (n_B):
///   d_i = d(a_i, B),  e_j = d(b_j, A)   (point-to-mesh for a mesh, nearest point for a set)
///   chamfer    = (mean_i d_i + mean_j e_j) / 2
///   rms        = sqrt((mean_i d_i^2 + mean_j e_j^2) / 2)
///   percentile = max(P_q(d), P_q(e))       (the partial Hausdorff distance at q)
///   hausdorff  = max(max_i d_i, max_j e_j)
/// Every direction weighs its samples equally; the two directions weigh equally whatever
/// n_A and n_B. P_q is the q-th percentile with linear interpolation between order
/// statistics: sorted x_0 <= ... <= x_{n-1}, h = (n - 1) q / 100, P_q = x_floor(h) +
/// (h - floor(h)) (x_floor(h)+1 - x_floor(h)) (numpy's default). Sums are in double; results
/// are in the input's units (metres in this project). A mesh is sampled with
/// sampleSurface(): ChamferOptions::samples points, seed ChamferOptions::seed for A and
/// seed + 1 for B.

#include "mesh/TriMesh.h"

#include <cstdint>
#include <vector>

namespace simulcap {

/// One direction: statistics of a set of distances.
struct DistanceStats {
  std::size_t count = 0;
  double mean = 0;        ///< sum x / n
  double rms = 0;         ///< sqrt(sum x^2 / n)
  double percentile = 0;  ///< P_q(x), q = percentile_q
  double percentile_q = 0;
  double max = 0;
};

struct ChamferResult {
  DistanceStats a_to_b;   ///< d(a_i, B) over the samples of A
  DistanceStats b_to_a;   ///< d(b_j, A) over the samples of B
  double chamfer = 0;     ///< (a_to_b.mean + b_to_a.mean) / 2
  double rms = 0;         ///< sqrt((a_to_b.rms^2 + b_to_a.rms^2) / 2)
  double percentile = 0;  ///< max(a_to_b.percentile, b_to_a.percentile)
  double hausdorff = 0;   ///< max(a_to_b.max, b_to_a.max)
};

struct ChamferOptions {
  std::size_t samples = 20000;  ///< points drawn on each mesh surface
  std::uint32_t seed = 0;       ///< mesh A uses seed, mesh B seed + 1
  double percentile = 95.0;     ///< q in [0, 100]
};

/// @brief Percentile P_q of @p values (linear interpolation, see the file comment).
/// Throws std::invalid_argument when empty, non-finite or q outside [0, 100].
double percentile(std::vector<float> values, double q);

/// @brief Statistics of non-negative distances; throws if empty or any is NaN/negative.
DistanceStats distanceStats(const std::vector<float>& distances, double percentile_q = 95.0);

/// @brief Combines the two directions as in the file comment.
ChamferResult chamferFromDistances(const std::vector<float>& a_to_b,
                                   const std::vector<float>& b_to_a, double percentile_q = 95.0);

/// @brief Mesh to mesh: both surfaces sampled, point-to-mesh distances both ways.
ChamferResult chamfer(const TriMesh& a, const TriMesh& b, const ChamferOptions& options = {});

/// @brief Point set A (e.g. a back-projected depth image) to mesh B: d(a_i, B) point-to-mesh
/// for the given points, e_j = distance of B's surface samples to the nearest point of A.
ChamferResult chamfer(const std::vector<Vec3f>& a, const TriMesh& b,
                      const ChamferOptions& options = {});

/// @brief Point set to point set: nearest-point distances both ways (samples unused).
ChamferResult chamfer(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b,
                      const ChamferOptions& options = {});

/// @brief Meshes with samples of their own choosing (e.g. their vertices, or a visible
/// subset): d(a_i, mesh_b) and d(b_j, mesh_a), point-to-mesh.
ChamferResult chamferSamples(const std::vector<Vec3f>& a_samples, const TriMesh& mesh_a,
                             const std::vector<Vec3f>& b_samples, const TriMesh& mesh_b,
                             double percentile_q = 95.0);

}  // namespace simulcap
