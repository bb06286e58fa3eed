#include "mesh/MeshChecks.h"

#include <CGAL/Polygon_mesh_processing/self_intersections.h>

#include <algorithm>
#include <iterator>
#include <map>
#include <numeric>

#include "mesh/CgalSurface.h"

namespace simulcap {

using cgal_surface::Surface;
using cgal_surface::toSurface;

std::string closedManifoldProblem(int vertexCount, const std::vector<Vec3i>& faces) {
  if (vertexCount <= 0 || faces.empty()) return "empty mesh";
  std::map<std::pair<int, int>, int> directed;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Vec3i& t = faces[f];
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= vertexCount)
        return "face " + std::to_string(f) + ": index out of range";
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
      return "face " + std::to_string(f) + ": degenerate";
    for (int k = 0; k < 3; ++k) {
      if (++directed[{t[k], t[(k + 1) % 3]}] > 1) {
        return "edge " + std::to_string(t[k]) + "-" + std::to_string(t[(k + 1) % 3]) +
               ": used twice in the same direction (non-manifold or inconsistent orientation)";
      }
    }
  }
  for (const auto& [e, count] : directed) {
    if (!directed.count({e.second, e.first})) {
      return "edge " + std::to_string(e.first) + "-" + std::to_string(e.second) +
             ": boundary (in one face only)";
    }
  }
  // Each vertex: its outgoing edges (next vertex around each face) form a single cycle.
  std::vector<std::vector<std::pair<int, int>>> fan(vertexCount);  // (next, prev) per face
  for (const Vec3i& t : faces) {
    for (int k = 0; k < 3; ++k) fan[t[k]].emplace_back(t[(k + 1) % 3], t[(k + 2) % 3]);
  }
  for (int v = 0; v < vertexCount; ++v) {
    if (fan[v].empty()) return "vertex " + std::to_string(v) + ": unreferenced";
    std::map<int, int> next;  // around v: prev -> next
    for (const auto& [a, p] : fan[v]) next[p] = a;
    int cur = fan[v][0].first, steps = 0;
    do {
      auto it = next.find(cur);
      if (it == next.end()) return "vertex " + std::to_string(v) + ": open fan";
      cur = it->second;
      ++steps;
    } while (cur != fan[v][0].first && steps <= static_cast<int>(fan[v].size()));
    if (steps != static_cast<int>(fan[v].size())) {
      return "vertex " + std::to_string(v) + ": non-manifold (several fans)";
    }
  }
  // One connected component.
  std::vector<int> parent(vertexCount);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Vec3i& t : faces) {
    parent[find(t[0])] = find(t[1]);
    parent[find(t[1])] = find(t[2]);
  }
  int components = 0;
  for (int v = 0; v < vertexCount; ++v) components += find(v) == v;
  if (components != 1) return std::to_string(components) + " connected components";
  return {};
}

bool meshSelfIntersects(const std::vector<Vec3f>& vertices, const std::vector<Vec3i>& faces) {
  std::vector<Eigen::Vector3d> v(vertices.size());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = vertices[i].cast<double>();
  const Surface mesh = toSurface(v, faces, "meshSelfIntersects");
  return CGAL::Polygon_mesh_processing::does_self_intersect(mesh);
}

std::vector<std::pair<int, int>> meshSelfIntersections(const std::vector<Vec3f>& vertices,
                                                       const std::vector<Vec3i>& faces) {
  std::vector<Eigen::Vector3d> v(vertices.size());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = vertices[i].cast<double>();
  const Surface mesh = toSurface(v, faces, "meshSelfIntersects");
  std::vector<std::pair<Surface::Face_index, Surface::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(mesh, std::back_inserter(pairs));
  std::vector<std::pair<int, int>> out;
  for (const auto& [a, b] : pairs) out.emplace_back(static_cast<int>(a), static_cast<int>(b));
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace simulcap
