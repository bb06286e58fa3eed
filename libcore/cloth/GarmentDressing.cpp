#include "cloth/GarmentDressing.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "base/Error.h"
#include "cloth/BodyCollision.h"
#include "cloth/ClothSolver.h"
#include "cloth/Garment.h"
#include "config/Config.h"

namespace simulcap {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using CgalMesh = CGAL::Surface_mesh<Point>;
using Primitive = CGAL::AABB_face_graph_triangle_primitive<CgalMesh>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

CgalMesh toCgal(const std::vector<Vec3f>& vertices, const std::vector<Vec3i>& faces) {
  CgalMesh m;
  for (const Vec3f& v : vertices) m.add_vertex(Point(v.x(), v.y(), v.z()));
  for (const Vec3i& f : faces) {
    if (m.add_face(CgalMesh::Vertex_index(f[0]), CgalMesh::Vertex_index(f[1]),
                   CgalMesh::Vertex_index(f[2])) == CgalMesh::null_face()) {
      throw std::invalid_argument("body mesh is not a manifold (face cannot be added)");
    }
  }
  return m;
}

/// Barycentrics of @p p (on or near triangle a, b, c), clamped to the triangle.
Vec3f barycentrics(const Point& p, const Point& a, const Point& b, const Point& c) {
  const Kernel::Vector_3 v0 = b - a, v1 = c - a, v2 = p - a;
  const double d00 = v0 * v0, d01 = v0 * v1, d11 = v1 * v1, d20 = v2 * v0, d21 = v2 * v1;
  const double den = d00 * d11 - d01 * d01;
  if (!(std::abs(den) > 0.0)) return Vec3f(1, 0, 0);
  double y = (d11 * d20 - d01 * d21) / den, z = (d00 * d21 - d01 * d20) / den;
  y = std::clamp(y, 0.0, 1.0), z = std::clamp(z, 0.0, 1.0 - y);
  return Vec3f(float(1.0 - y - z), float(y), float(z));
}

}  // namespace

GarmentBinding bindGarmentToBody(const BodyModel& body, const Eigen::VectorXd& beta,
                                 const TriMesh& garment, int smoothingIterations) {
  const std::vector<Vec3f>& garmentRest = garment.vertices;
  if (garmentRest.empty()) throw std::invalid_argument("bindGarmentToBody: empty garment");
  const std::vector<Vec3f> rest = restBodyVertices(body, beta);
  CgalMesh m = toCgal(rest, body.faces);
  AabbTree tree(CGAL::faces(m).first, CGAL::faces(m).second, m);
  tree.accelerate_distance_queries();
  GarmentBinding b;
  b.restVertices = garmentRest;
  b.joints.resize(garmentRest.size());
  b.weights.resize(garmentRest.size());
  const int n = static_cast<int>(garmentRest.size());
  for (const Vec3i& f : garment.faces) {
    if ((f.array() < 0).any() || (f.array() >= n).any()) {
      throw std::invalid_argument("bindGarmentToBody: face index out of range");
    }
  }
  std::vector<float> dense(static_cast<std::size_t>(n) * kJointCount, 0.0f);
  for (int i = 0; i < n; ++i) {
    const Vec3f& x = garmentRest[i];
    const auto [c, face] = tree.closest_point_and_primitive(Point(x.x(), x.y(), x.z()));
    const Vec3i& f = body.faces[face.idx()];
    const Vec3f bc = barycentrics(c, m.point(CgalMesh::Vertex_index(f[0])),
                                  m.point(CgalMesh::Vertex_index(f[1])),
                                  m.point(CgalMesh::Vertex_index(f[2])));
    float* wi = dense.data() + kJointCount * i;
    for (int k = 0; k < 3; ++k) {
      for (int s = 0; s < kMaxInfluences; ++s) {
        wi[body.skinJoints[f[k]][s]] += bc[k] * body.skinWeights[f[k]][s];
      }
    }
  }
  // Jacobi smoothing over the garment's edges: w_i <- (w_i + sum_j w_j) / (1 + deg i).
  std::vector<std::vector<int>> neighbours(n);
  for (const Vec3i& f : garment.faces) {
    for (int k = 0; k < 3; ++k) {
      neighbours[f[k]].push_back(f[(k + 1) % 3]);
      neighbours[f[k]].push_back(f[(k + 2) % 3]);
    }
  }
  for (auto& list : neighbours) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  std::vector<float> next(dense.size());
  for (int it = 0; it < smoothingIterations; ++it) {
    for (int i = 0; i < n; ++i) {
      float* out = next.data() + kJointCount * i;
      const float* own = dense.data() + kJointCount * i;
      std::copy(own, own + kJointCount, out);
      for (int j : neighbours[i]) {
        const float* w = dense.data() + kJointCount * j;
        for (int k = 0; k < kJointCount; ++k) out[k] += w[k];
      }
      const float inv = 1.0f / float(1 + neighbours[i].size());
      for (int k = 0; k < kJointCount; ++k) out[k] *= inv;
    }
    dense.swap(next);
  }
  for (int i = 0; i < n; ++i) {
    const float* wi = dense.data() + kJointCount * i;
    std::array<int, kJointCount> order;
    for (int k = 0; k < kJointCount; ++k) order[k] = k;
    std::stable_sort(order.begin(), order.end(), [&](int a, int c) { return wi[a] > wi[c]; });
    float total = 0.0f;
    for (int s = 0; s < kMaxInfluences; ++s) total += wi[order[s]];
    for (int s = 0; s < kMaxInfluences; ++s) {
      b.joints[i][s] = order[s];
      b.weights[i][s] = wi[order[s]] / total;
    }
  }
  return b;
}

std::vector<Vec3f> skinGarment(const GarmentBinding& binding, const SkinningWorkspace& ws) {
  std::vector<Vec3f> out(binding.restVertices.size());
  const double* A = ws.skinTransforms.data();
  for (std::size_t i = 0; i < out.size(); ++i) {
    const Eigen::Vector3d x = binding.restVertices[i].cast<double>();
    Eigen::Vector3d y = Eigen::Vector3d::Zero();
    for (int s = 0; s < kMaxInfluences; ++s) {
      const double w = binding.weights[i][s];
      if (w == 0.0) continue;
      const double* T = A + 12 * binding.joints[i][s];
      for (int r = 0; r < 3; ++r) {
        y[r] += w * (T[4 * r] * x[0] + T[4 * r + 1] * x[1] + T[4 * r + 2] * x[2] + T[4 * r + 3]);
      }
    }
    out[i] = y.cast<float>();
  }
  return out;
}

std::vector<int> resolveBodyPenetration(const TriMesh& body, float clearance,
                                        std::vector<Vec3f>& cloth, bool insideOnly) {
  CgalMesh m = toCgal(body.vertices, body.faces);
  AabbTree tree(CGAL::faces(m).first, CGAL::faces(m).second, m);
  tree.accelerate_distance_queries();
  CGAL::Side_of_triangle_mesh<CgalMesh, Kernel> side(tree);
  std::vector<int> moved;
  for (std::size_t i = 0; i < cloth.size(); ++i) {
    Vec3f& v = cloth[i];
    const Point p(v.x(), v.y(), v.z());
    const auto [c, face] = tree.closest_point_and_primitive(p);
    const double d = std::sqrt(CGAL::squared_distance(p, c));
    const bool inside = side(p) == CGAL::ON_BOUNDED_SIDE;
    if (!inside && (insideOnly || d >= clearance)) continue;
    Kernel::Vector_3 dir = inside ? c - p : p - c;
    if (d < 1e-9) {
      const Vec3i& f = body.faces[face.idx()];
      const Vec3f n = (body.vertices[f[1]] - body.vertices[f[0]])
                          .cross(body.vertices[f[2]] - body.vertices[f[0]]);
      dir = Kernel::Vector_3(n.x(), n.y(), n.z());
    }
    dir = dir / std::sqrt(dir.squared_length());
    const Point q = c + double(clearance) * dir;
    v = Vec3f(float(q.x()), float(q.y()), float(q.z()));
    moved.push_back(static_cast<int>(i));
  }
  return moved;
}

DressingParams DressingParams::fromConfig(const Config& config) {
  DressingParams p;
  p.weightSmoothingIterations = config.get<int>("cloth.dressing.weight_smoothing_iterations");
  p.clearance = config.get<float>("cloth.dressing.clearance_m");
  p.settleFrames = config.get<int>("cloth.dressing.settle_frames");
  if (p.weightSmoothingIterations < 0) {
    throw UsageError("config: cloth.dressing.weight_smoothing_iterations must be >= 0");
  }
  if (!std::isfinite(p.clearance) || p.clearance < 0.0f) {
    throw UsageError("config: cloth.dressing.clearance_m must be >= 0");
  }
  if (p.settleFrames < 0) throw UsageError("config: cloth.dressing.settle_frames must be >= 0");
  return p;
}

int dressAndSettle(ClothSolver& solver, BodyCollider& collider, const TriMesh& body,
                   std::vector<Vec3f> start, const DressingParams& params) {
  const int moved = static_cast<int>(resolveBodyPenetration(body, params.clearance, start).size());
  solver.setPositions(start);
  for (int i = 0; i < solver.vertexCount(); ++i) solver.setVelocity(i, Vec3f::Zero());
  for (int f = 0; f < params.settleFrames; ++f) solver.advanceFrame(collider);
  return moved;
}

}  // namespace simulcap
