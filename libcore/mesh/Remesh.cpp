#include "mesh/Remesh.h"

#include <CGAL/Polygon_mesh_processing/remesh.h>

#include <algorithm>
#include <cmath>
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

TriMesh remeshAvoidingSelfIntersections(const TriMesh& fine, double targetEdgeM, int iterations, int rounds,
                                        double radiusM, int* roundsUsed, int* remaining) {
  TriMesh out = remeshIsotropic(fine, targetEdgeM, iterations);
  std::vector<std::pair<int, int>> pairs = meshSelfIntersections(out.vertices, out.faces);
  int round = 0;
  std::vector<Vec3f> hot;  // the intersections found so far (the corners of their faces)
  for (; !pairs.empty() && round < rounds; ++round) {
    for (const auto& [a, b] : pairs)
      for (int f : {a, b})
        for (int k = 0; k < 3; ++k) hot.push_back(out.vertices[out.faces[f][k]]);
    const double r2 = std::pow(radiusM * std::pow(2.0, round), 2);
    cgal_surface::Surface s = cgal_surface::toSurface(fine.vertices, fine.faces, "remeshAvoidingSelfIntersections");
    std::vector<cgal_surface::Surface::Face_index> coarse;  // the faces away from every intersection
    for (std::size_t f = 0; f < fine.faces.size(); ++f) {
      bool near = false;
      for (int k = 0; k < 3 && !near; ++k)
        for (const Vec3f& h : hot) {
          if ((fine.vertices[fine.faces[f][k]] - h).squaredNorm() < r2) {
            near = true;
            break;
          }
        }
      if (!near) coarse.push_back(cgal_surface::Surface::Face_index(static_cast<std::uint32_t>(f)));
    }
    PMP::isotropic_remeshing(coarse, targetEdgeM, s, CGAL::parameters::number_of_iterations(iterations));
    out = cgal_surface::fromSurface(s);
    pairs = meshSelfIntersections(out.vertices, out.faces);
  }
  if (roundsUsed) *roundsUsed = round;
  if (remaining) *remaining = static_cast<int>(pairs.size());
  return out;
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
  r.selfIntersectionTested = checkSelfIntersection && r.manifoldProblem.empty();
  r.selfIntersects = r.selfIntersectionTested && meshSelfIntersects(m.vertices, m.faces);
  return r;
}

OrderedJson meshReportJson(const MeshReport& r) {
  OrderedJson j;
  j["vertices"] = r.vertices;
  j["faces"] = r.faces;
  j["edges"] = r.edges;
  j["components"] = r.components;
  j["boundary_edges"] = r.boundaryEdges;
  j["closed_manifold"] = r.manifoldProblem.empty();
  if (!r.manifoldProblem.empty()) j["manifold_problem"] = r.manifoldProblem;
  if (r.selfIntersectionTested) j["self_intersects"] = r.selfIntersects;
  j["genus"] = r.genus;
  j["edge_mean_m"] = r.edgeMeanM;
  j["edge_min_m"] = r.edgeMinM;
  j["edge_max_m"] = r.edgeMaxM;
  j["edge_share_within_tolerance"] = r.edgeShareWithin;
  return j;
}

}  // namespace simulcap
