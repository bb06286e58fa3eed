#pragma once
/// @file Remesh.h
/// @brief Isotropic remeshing of a closed surface to a target edge (CGAL's
/// Polygon_mesh_processing::isotropic_remeshing; the paper uses Instant Meshes, Jakob et al.
/// 2015) and the report of what a stage needs of the result: closed, 2-manifold, one
/// component, no self-intersection, its genus and its edge lengths.

#include <string>

#include "base/Json.h"
#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief @p in remeshed to edges near @p targetEdgeM (CGAL keeps them within [4/5, 4/3] of
/// its target; the caller corrects its about 10 % short mean), @p iterations rounds.
/// std::runtime_error for a non-manifold input.
TriMesh remeshIsotropic(const TriMesh& in, double targetEdgeM, int iterations);

/// @brief remeshIsotropic of @p fine (itself free of self-intersections), and where the
/// result intersects itself (parts of the surface closer than the edge, e.g. the walls of
/// a narrow slot between a sleeve and the arm) the faces of @p fine within @p radiusM of the
/// intersections are left at their own resolution while the rest is remeshed again; the
/// radius doubles each round, up to @p rounds rounds. @p roundsUsed gets the rounds taken
/// (0: none needed), @p remaining the intersecting pairs left (0 when avoided).
TriMesh remeshAvoidingSelfIntersections(const TriMesh& fine, double targetEdgeM, int iterations, int rounds,
                                        double radiusM, int* roundsUsed = nullptr, int* remaining = nullptr);

struct MeshReport {
  int vertices = 0, faces = 0, edges = 0;
  int components = 0;         ///< connected by shared vertices
  int boundaryEdges = 0;
  std::string manifoldProblem;  ///< closedManifoldProblem ("" when closed, manifold, one component)
  bool selfIntersects = false;
  bool selfIntersectionTested = false;  ///< meshReport ran the (slow) exact test
  int genus = -1;             ///< (2 - V + E - F) / 2 of a closed connected surface, else -1
  double edgeMeanM = 0, edgeMinM = 0, edgeMaxM = 0;
  double edgeShareWithin = 0;  ///< share of edges within the tolerance of the target (if given)

  /// @brief "" or the first failed check: not closed/manifold/one component, or self-intersecting.
  std::string problem() const;
};

/// @brief The report of @p m; edgeShareWithin counts edges within @p tolerance (relative)
/// of @p targetEdgeM when it is > 0. @p checkSelfIntersection: CGAL's exact test (seconds on
/// 100k faces).
MeshReport meshReport(const TriMesh& m, double targetEdgeM = 0, double tolerance = 0.3,
                      bool checkSelfIntersection = true);

/// @brief @p r as report.json writes it (vertices, faces, edges, components, boundary_edges,
/// closed_manifold and the problem, self_intersects, genus, edge_mean/min/max_m,
/// edge_share_within_tolerance).
OrderedJson meshReportJson(const MeshReport& r);

}  // namespace simulcap
