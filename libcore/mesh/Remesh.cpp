#include "mesh/Remesh.h"

#include <CGAL/Polygon_mesh_processing/remesh.h>

#include <algorithm>
#include <map>
#include <numeric>

#include "mesh/CgalSurface.h"
#include "mesh/MeshChecks.h"

namespace simulcap {

namespace PMP = CGAL::Polygon_mesh_processing;

TriMesh remeshIsotropic(const TriMesh& in, double targetEdgeM, int iterations) {
  cgal_surface::Surface m = cgal_surface::toSurface(in.vertices, in.faces, "remeshIsotropic");
  PMP::isotropic_remeshing(faces(m), targetEdgeM, m, CGAL::parameters::number_of_iterations(iterations));
  return cgal_surface::fromSurface(m);
}

std::string MeshReport::problem() const {
  if (!manifoldProblem.empty()) return manifoldProblem;
  if (selfIntersects) return "the surface intersects itself";
  return "";
}

MeshReport meshReport(const TriMesh& m, double targetEdgeM, double tolerance, bool checkSelfIntersection) {
  MeshReport r;
  r.vertices = static_cast<int>(m.vertices.size());
  r.faces = static_cast<int>(m.faces.size());
  std::map<std::pair<int, int>, int> edgeFaces;
  for (const Vec3i& f : m.faces)
    for (int k = 0; k < 3; ++k) ++edgeFaces[std::minmax(f[k], f[(k + 1) % 3])];
  r.edges = static_cast<int>(edgeFaces.size());
  std::vector<int> parent(m.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  int within = 0;
  double sum = 0;
  r.edgeMinM = edgeFaces.empty() ? 0.0 : 1e30;
  for (const auto& [e, count] : edgeFaces) {
    r.boundaryEdges += count == 1;
    parent[find(e.second)] = find(e.first);
    const double l = (m.vertices[e.first] - m.vertices[e.second]).norm();
    sum += l, r.edgeMinM = std::min(r.edgeMinM, l), r.edgeMaxM = std::max(r.edgeMaxM, l);
    within += targetEdgeM > 0 && std::abs(l - targetEdgeM) <= tolerance * targetEdgeM;
  }
  std::vector<char> used(m.vertices.size(), 0);
  for (const Vec3i& f : m.faces) used[f[0]] = used[f[1]] = used[f[2]] = 1;
  for (std::size_t v = 0; v < m.vertices.size(); ++v) r.components += used[v] && find(static_cast<int>(v)) == static_cast<int>(v);
  if (r.edges > 0) r.edgeMeanM = sum / r.edges, r.edgeShareWithin = targetEdgeM > 0 ? double(within) / r.edges : 0.0;
  r.manifoldProblem = closedManifoldProblem(r.vertices, m.faces);
  if (r.manifoldProblem.empty()) r.genus = (2 - r.vertices + r.edges - r.faces) / 2;
  r.selfIntersects = checkSelfIntersection && r.manifoldProblem.empty() && meshSelfIntersects(m.vertices, m.faces);
  return r;
}

}  // namespace simulcap
