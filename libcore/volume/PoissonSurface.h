#pragma once
/// @file PoissonSurface.h
/// @brief Stage `mesh`'s hole filling (paper Sec. 3: Poisson reconstruction, Kazhdan et al.
/// 2006, at octree depth 8): oriented points of the fused surface and a watertight surface
/// through them, solved on OpenVDB's sparse grid.
///
/// poissonSurface: the cell h = (bounding cube side) / 2^depth. Each point's normal is
/// splatted trilinearly into a vector field V and smoothed by a 3x3x3 mean (the B-spline
/// smoothing of the paper's octree functions, approximated). The domain is a band of
/// bandCells cells around the points plus every cell the band encloses (flood-filled from
/// the bounding box). The indicator chi solves the index-space Laplacian
///   Delta chi = -div V          (central differences; chi rises inwards, ~1 inside)
/// with chi = 0 outside the domain (OpenVDB's PCG, tools/poisson). The surface is chi's
/// level at the mean of chi over the points (the paper's iso-value), meshed with
/// volumeToMesh, its largest component kept, counter-clockwise from outside.

#include <vector>

#include <Eigen/Core>
#include <openvdb/openvdb.h>

#include "mesh/TriMesh.h"

namespace simulcap {

struct OrientedPoints {
  std::vector<Vec3f> points;
  std::vector<Vec3f> normals;  ///< unit, outward
};

/// @brief The zero crossings of @p tsdf in observed cells (weight at least @p minWeight at
/// every corner) with the TSDF's gradient as normal: the vertices of the level set's mesh
/// (volumeToMesh) there.
OrientedPoints orientedPointsOf(const openvdb::FloatGrid& tsdf, const openvdb::FloatGrid& weight, float minWeight);

struct PoissonParams {
  int depth = 8;            ///< h = bounding cube side / 2^depth
  int bandCells = 6;        ///< the domain's band around the points (cells; closes holes up to twice this)
  double tolerance = 1e-4;  ///< PCG relative residual
  int maxIterations = 400;
  double adaptivity = 0.0;  ///< volumeToMesh's (0 uniform cells; more: fewer faces where flat)
};

struct PoissonStats {
  double cellM = 0;
  int domainVoxels = 0;
  int iterations = 0;
  double residual = 0;
  double isoValue = 0;
  int components = 0;  ///< of the level set before the largest is kept
  double splatS = 0, solveS = 0, meshS = 0;
  openvdb::FloatGrid::Ptr indicator;  ///< chi over the domain (for previews and checks)
};

/// @brief The Poisson surface of @p in. std::invalid_argument with fewer than 100 points,
/// sizes that differ or non-finite values; std::runtime_error if the solve yields no surface.
TriMesh poissonSurface(const OrientedPoints& in, const PoissonParams& params, PoissonStats* stats = nullptr);

}  // namespace simulcap
