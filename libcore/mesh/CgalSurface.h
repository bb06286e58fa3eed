#pragma once
/// @file CgalSurface.h
/// @brief TriMesh <-> CGAL::Surface_mesh for the .cpp files that run CGAL algorithms (AABB
/// trees, inside tests, remeshing, self-intersection). Include it only from a .cpp: it
/// pulls in CGAL, whose users get -frounding-math.

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "mesh/TriMesh.h"

namespace simulcap::cgal_surface {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Surface = CGAL::Surface_mesh<Point>;

/// @brief A CGAL surface with the same vertex and face order; std::runtime_error naming
/// @p who when a face cannot be added (non-manifold input).
template <class V>
Surface toSurface(const std::vector<V>& vertices, const std::vector<Vec3i>& faces,
                  const std::string& who) {
  Surface m;
  std::vector<Surface::Vertex_index> ids;
  ids.reserve(vertices.size());
  for (const V& v : vertices) ids.push_back(m.add_vertex(Point(v.x(), v.y(), v.z())));
  for (const Vec3i& f : faces) {
    if (m.add_face(ids[f[0]], ids[f[1]], ids[f[2]]) == Surface::null_face()) {
      throw std::runtime_error(who + ": non-manifold face while building the surface");
    }
  }
  return m;
}

/// @brief The surface back as a TriMesh (after removing deleted elements; no normals).
inline TriMesh fromSurface(Surface& m) {
  m.collect_garbage();
  TriMesh out;
  out.vertices.reserve(m.number_of_vertices());
  for (auto v : m.vertices()) {
    const Point& p = m.point(v);
    out.vertices.emplace_back(float(p.x()), float(p.y()), float(p.z()));
  }
  for (auto f : m.faces()) {
    Vec3i t;
    int k = 0;
    for (auto v : CGAL::vertices_around_face(m.halfedge(f), m)) t[k++] = int(v.idx());
    out.faces.push_back(t);
  }
  return out;
}

}  // namespace simulcap::cgal_surface
