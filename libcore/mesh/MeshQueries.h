#pragma once
/// @file MeshQueries.h
/// @brief Point queries against triangle meshes (CGAL AABB trees: closest points, signed
/// distance to a closed mesh) and the boundary loops of an open one.

#include <vector>

#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief Signed distance of each point to a closed, consistently oriented triangle
/// mesh: positive outside, negative inside (CGAL AABB tree and ray parity).
std::vector<double> signedDistanceToClosedMesh(const TriMesh& closedMesh,
                                               const std::vector<Vec3f>& points);

/// @brief The closest point of a triangle mesh to a query point, its face, and (when asked)
/// whether the query lies inside the closed mesh.
struct ClosestMeshPoint {
  Vec3f point = Vec3f::Zero();
  int face = -1;
  bool inside = false;
};

/// @brief closestPoint of every query on @p mesh (CGAL AABB tree; with @p insideTest the
/// mesh must be closed and consistently oriented: ray parity). One tree per call.
std::vector<ClosestMeshPoint> closestPointsOnMesh(const TriMesh& mesh,
                                                  const std::vector<Vec3f>& points,
                                                  bool insideTest);

/// @brief Boundary loops of a mesh as vertex index cycles (a vertex on two loops is
/// visited by both); empty for a closed mesh.
std::vector<std::vector<int>> meshBoundaryLoops(const TriMesh& mesh);

}  // namespace simulcap
