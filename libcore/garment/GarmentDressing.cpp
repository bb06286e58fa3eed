#include "garment/GarmentDressing.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "base/Error.h"
#include "cloth/BodyCollision.h"
#include "cloth/ClothSolver.h"
#include "garment/Garment.h"
#include "config/Config.h"

// The CGAL queries live in Garment.cpp (closestPointsOnMesh): one translation unit
// instantiates the AABB tree, which is the slowest thing to compile in the project.

namespace simulcap {

GarmentBinding bindGarmentToBody(const BodyModel& body, const Eigen::VectorXd& beta,
                                 const TriMesh& garment, int smoothingIterations) {
  const std::vector<Vec3f>& garmentRest = garment.vertices;
  if (garmentRest.empty()) throw std::invalid_argument("bindGarmentToBody: empty garment");
  TriMesh restBody;
  restBody.vertices = restBodyVertices(body, beta);
  restBody.faces = body.faces;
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
  const std::vector<ClosestMeshPoint> closest = closestPointsOnMesh(restBody, garmentRest, false);
  std::vector<float> dense(static_cast<std::size_t>(n) * kJointCount, 0.0f);
  for (int i = 0; i < n; ++i) {
    const Vec3i& f = body.faces[closest[i].face];
    Vec3f bc;
    closestPointOnTriangle(closest[i].point, restBody.vertices[f[0]], restBody.vertices[f[1]],
                           restBody.vertices[f[2]], bc);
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
  const std::vector<ClosestMeshPoint> closest = closestPointsOnMesh(body, cloth, true);
  std::vector<int> moved;
  for (std::size_t i = 0; i < cloth.size(); ++i) {
    const Eigen::Vector3d p = cloth[i].cast<double>(), c = closest[i].point.cast<double>();
    const double d = (p - c).norm();
    const bool inside = closest[i].inside;
    if (!inside && (insideOnly || d >= clearance)) continue;
    Eigen::Vector3d dir = inside ? Eigen::Vector3d(c - p) : Eigen::Vector3d(p - c);
    if (d < 1e-9) {
      const Vec3i& f = body.faces[closest[i].face];
      dir = (body.vertices[f[1]] - body.vertices[f[0]])
                .cross(body.vertices[f[2]] - body.vertices[f[0]])
                .cast<double>();
    }
    const Eigen::Vector3d q = c + double(clearance) * dir.normalized();
    cloth[i] = q.cast<float>();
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
