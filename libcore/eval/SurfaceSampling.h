#pragma once
/// @file SurfaceSampling.h
/// @brief Deterministic area-weighted random points on a triangle mesh.
///
/// Each sample picks face f with probability area_f / sum area (inverse CDF of the face
/// areas, binary search), then a uniform point of that triangle (a, b, c):
///   p = (1 - sqrt r1) a + sqrt r1 (1 - r2) b + sqrt r1 r2 c,   r1, r2 uniform in [0, 1)
/// (Osada et al. 2002). The random numbers come from std::mt19937 seeded with @p seed and
/// turned into doubles by our own 53-bit conversion (not std::uniform_real_distribution,
/// whose output differs between standard libraries), so the same seed gives the same
/// samples on every platform and build. Serial: the n-th sample depends on the n-1 before.

#include "mesh/TriMesh.h"

#include <cstdint>
#include <vector>

namespace simulcap {

struct SurfaceSamples {
  std::vector<Vec3f> points;  ///< on the surface
  std::vector<int> faces;     ///< the face each point lies on
};

/// @brief @p count area-weighted samples of @p mesh. Throws std::invalid_argument for a
/// mesh without faces, an invalid mesh, or a total area of zero.
SurfaceSamples sampleSurface(const TriMesh& mesh, std::size_t count, std::uint32_t seed);

/// @brief Total surface area, sum over faces of |(b - a) x (c - a)| / 2 (double).
double surfaceArea(const TriMesh& mesh);

}  // namespace simulcap
