#pragma once
/// @file TriMesh.h
/// @brief The project's triangle mesh: flat arrays of positions, faces and optional
/// per-vertex normals and colours. Connectivity-heavy work converts to OpenMesh or CGAL.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace simulcap {

using Vec3f = Eigen::Vector3f;
using Vec3i = Eigen::Vector3i;
using Rgb8 = Eigen::Matrix<std::uint8_t, 3, 1>;

struct TriMesh {
  std::vector<Vec3f> vertices;
  std::vector<Vec3i> faces;    ///< counter-clockwise seen from outside
  std::vector<Vec3f> normals;  ///< per vertex; empty or vertices.size()
  std::vector<Rgb8> colors;    ///< per vertex RGB; empty or vertices.size()

  std::size_t vertexCount() const { return vertices.size(); }
  std::size_t faceCount() const { return faces.size(); }
  bool hasNormals() const { return !normals.empty(); }
  bool hasColors() const { return !colors.empty(); }
};

/// @brief Area-weighted vertex normals (unit length; zero for isolated vertices).
void computeVertexNormals(TriMesh& mesh);

/// @brief Appends @p part to @p into (its faces re-indexed after into's vertices). Normals
/// and colours are kept where both meshes have them (or @p into is empty), else dropped.
void appendMesh(TriMesh& into, const TriMesh& part);

/// @brief @p mesh under the rigid transform @p T (p' = R p + t; normals rotated).
TriMesh transformMesh(const TriMesh& mesh, const Eigen::Matrix4f& T);

/// @brief Renumbers the vertices in Morton (z-order) of their positions (10 bits per axis
/// over the bounding box; ties keep the old order) and sorts the faces by their smallest
/// new index, carrying normals and colours along: neighbours in space become neighbours
/// in memory, which the per-vertex loops of the simulator and the collision searches
/// gather from. The surface is unchanged; face orientation is kept. (CGAL's spatial_sort
/// would do too, but the mesh module stays free of CGAL; a Morton key is enough here.)
TriMesh sortVerticesSpatially(const TriMesh& mesh);

/// @brief Empty string if the mesh is well formed (indices in range, finite positions,
/// attribute arrays of matching size), else a description of the first problem.
std::string validateMesh(const TriMesh& mesh);

/// @brief Axis-aligned bounds; min > max for an empty mesh.
void meshBounds(const TriMesh& mesh, Vec3f& min, Vec3f& max);

/// @brief Procedural shapes for tests and benchmarks (outward-facing, closed).
TriMesh makeUvSphere(const Vec3f& center, float radius, int rings, int segments);
/// @brief A square in the plane through @p center with normal @p normal, side @p size,
/// split into 2*n*n triangles.
TriMesh makeQuad(const Vec3f& center, const Vec3f& normal, float size, int n);

}  // namespace simulcap
