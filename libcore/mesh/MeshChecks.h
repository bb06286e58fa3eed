#pragma once
/// @file MeshChecks.h
/// @brief Validity checks of closed triangle meshes: manifoldness and self-intersection
/// (the default body's generator, the avatar's meshes, tests).

#include <string>
#include <utility>
#include <vector>

#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief Empty if @p faces over @p vertexCount vertices form a closed, consistently
/// oriented 2-manifold with a single connected component that uses every vertex (each
/// edge in exactly two faces, once in each direction; each vertex's faces one fan; no
/// degenerate face), else a description of the first problem.
std::string closedManifoldProblem(int vertexCount, const std::vector<Vec3i>& faces);

/// @brief True if two triangles of the mesh that do not share a vertex or an edge
/// intersect, or adjacent ones overlap (CGAL, exact predicates).
bool meshSelfIntersects(const std::vector<Vec3f>& vertices, const std::vector<Vec3i>& faces);

/// @brief The pairs of intersecting triangles (face indices) of meshSelfIntersects.
std::vector<std::pair<int, int>> meshSelfIntersections(const std::vector<Vec3f>& vertices,
                                                       const std::vector<Vec3i>& faces);

}  // namespace simulcap
