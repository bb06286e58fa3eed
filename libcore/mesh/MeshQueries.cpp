#include "mesh/MeshQueries.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Side_of_triangle_mesh.h>

#include <cmath>
#include <map>
#include <optional>
#include <utility>

#include "mesh/CgalSurface.h"

namespace simulcap {

namespace {

using cgal_surface::Kernel;
using cgal_surface::Point;
using cgal_surface::Surface;
using cgal_surface::toSurface;
using Primitive = CGAL::AABB_face_graph_triangle_primitive<Surface>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

}  // namespace

std::vector<double> signedDistanceToClosedMesh(const TriMesh& closedMesh,
                                               const std::vector<Vec3f>& points) {
  Surface m = toSurface(closedMesh.vertices, closedMesh.faces, "signedDistanceToClosedMesh");
  AabbTree tree(faces(m).first, faces(m).second, m);
  tree.accelerate_distance_queries();
  CGAL::Side_of_triangle_mesh<Surface, Kernel> side(tree);
  std::vector<double> out;
  out.reserve(points.size());
  for (const Vec3f& v : points) {
    const Point p(v.x(), v.y(), v.z());
    const double d = std::sqrt(tree.squared_distance(p));
    out.push_back(side(p) == CGAL::ON_BOUNDED_SIDE ? -d : d);
  }
  return out;
}

std::vector<ClosestMeshPoint> closestPointsOnMesh(const TriMesh& mesh,
                                                  const std::vector<Vec3f>& points,
                                                  bool insideTest) {
  Surface m = toSurface(mesh.vertices, mesh.faces, "closestPointsOnMesh");
  AabbTree tree(faces(m).first, faces(m).second, m);
  tree.accelerate_distance_queries();
  std::optional<CGAL::Side_of_triangle_mesh<Surface, Kernel>> side;
  if (insideTest) side.emplace(tree);
  std::vector<ClosestMeshPoint> out(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Point p(points[i].x(), points[i].y(), points[i].z());
    const auto [c, face] = tree.closest_point_and_primitive(p);
    out[i].point = Vec3f(float(c.x()), float(c.y()), float(c.z()));
    out[i].face = static_cast<int>(face.idx());
    out[i].inside = insideTest && (*side)(p) == CGAL::ON_BOUNDED_SIDE;
  }
  return out;
}

std::vector<std::vector<int>> meshBoundaryLoops(const TriMesh& mesh) {
  // directed boundary half-edges: an edge (a, b) of a face with no (b, a) in any face
  std::map<std::pair<int, int>, int> directed;
  for (const Vec3i& f : mesh.faces) {
    for (int k = 0; k < 3; ++k) ++directed[{f[k], f[(k + 1) % 3]}];
  }
  std::multimap<int, int> next;  // boundary half-edge b -> a (reversed, as a border walk)
  for (const auto& [e, c] : directed) {
    if (!directed.count({e.second, e.first})) next.emplace(e.first, e.second);
  }
  std::vector<std::vector<int>> loops;
  while (!next.empty()) {
    auto it = next.begin();
    std::vector<int> loop{it->first};
    int cur = it->second;
    next.erase(it);
    while (cur != loop.front()) {
      loop.push_back(cur);
      auto n = next.find(cur);
      if (n == next.end()) break;  // open chain (non-manifold input)
      cur = n->second;
      next.erase(n);
    }
    loops.push_back(loop);
  }
  return loops;
}

}  // namespace simulcap
