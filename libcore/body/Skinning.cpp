#include "body/Skinning.h"

#include "body/PoseIncrement.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "body/BodyModelIO.h"

namespace simulcap {

namespace {

constexpr int kParallelMinVertices = 4096;
constexpr int kVertexGrain = 1024;

/// @brief True if @p joint is @p ancestor or lies below it in the tree.
bool inSubtree(int joint, int ancestor) {
  for (int j = joint; j >= 0; j = kJointParents[j]) {
    if (j == ancestor) return true;
  }
  return false;
}

/// @brief Runs @p body(begin, end) over the vertices, split with TBB for large models
/// unless @p parallel is false (then on the calling thread only: SkinningResults::parallel).
template <class F>
void forVertices(int n, bool parallel, const F& body) {
  if (!parallel || n < kParallelMinVertices) {
    body(0, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, n, kVertexGrain),
                    [&](const tbb::blocked_range<int>& r) { body(r.begin(), r.end()); });
}

/// @brief The per-call forward kinematics: Q_k, p_k, A_k and, for the shape Jacobian,
/// P_k and C_k (formulas in Skinning.h).
void posedTransforms(const SkinningModel& model, const BodyPose& pose, bool shapeTerms,
                     SkinningWorkspace& ws) {
  const int S = model.shapeCount;
  const JointPositions& J = ws.restJoints;
  for (int k = 0; k < kJointCount; ++k) {
    const int p = kJointParents[k];
    const Eigen::Matrix3d local = axisAngleToMatrix(pose.rotations[k]);
    if (p < 0) {
      ws.jointRotations[k] = local;
      ws.jointPositions[k] = J[k] + pose.translation;
    } else {
      ws.jointRotations[k] = ws.jointRotations[p] * local;
      ws.jointPositions[k] = ws.jointPositions[p] + ws.jointRotations[p] * (J[k] - J[p]);
    }
    const Eigen::Matrix3d& Q = ws.jointRotations[k];
    const Eigen::Vector3d b = ws.jointPositions[k] - Q * J[k];
    double* A = ws.skinTransforms.data() + 12 * k;
    for (int r = 0; r < 3; ++r) {
      A[4 * r + 0] = Q(r, 0), A[4 * r + 1] = Q(r, 1), A[4 * r + 2] = Q(r, 2), A[4 * r + 3] = b[r];
    }
    if (!shapeTerms || S == 0) continue;
    const double* RSk = model.jointShapeDirs.data() + 3 * S * k;
    double* P = ws.jointPositionShapeJacobians.data() + 3 * S * k;
    double* C = ws.jointShapeTerms.data() + 3 * S * k;
    if (p < 0) {
      std::copy(RSk, RSk + 3 * S, P);
    } else {
      const double* RSp = model.jointShapeDirs.data() + 3 * S * p;
      const double* Pp = ws.jointPositionShapeJacobians.data() + 3 * S * p;
      const Eigen::Matrix3d& Qp = ws.jointRotations[p];
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < S; ++c) {
          double sum = Pp[S * r + c];
          for (int m = 0; m < 3; ++m) sum += Qp(r, m) * (RSk[S * m + c] - RSp[S * m + c]);
          P[S * r + c] = sum;
        }
      }
    }
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < S; ++c) {
        double sum = P[S * r + c];
        for (int m = 0; m < 3; ++m) sum -= Q(r, m) * RSk[S * m + c];
        C[S * r + c] = sum;
      }
    }
  }
}

/// @brief The point loop over [begin, end): LBS and the requested Jacobians (kRestShape:
/// the rest positions move with beta by restShapeDirs).
template <bool kPoseJac, bool kShapeJac, bool kRestShape>
void skinRange(const SkinInfluences& inf, const double* rest, const double* restShapeDirs,
               const SkinningWorkspace& ws, SkinningResults& res, int begin, int end) {
  const int S = res.shapeCount;
  const double* A = ws.skinTransforms.data();
  double* out = res.vertices.data();
  for (int i = begin; i < end; ++i) {
    const double vx = rest[3 * i], vy = rest[3 * i + 1], vz = rest[3 * i + 2];
    const int count = inf.influenceCount[i];
    const std::uint8_t* joints = inf.influenceJoints.data() + kMaxInfluences * i;
    const double* weights = inf.influenceWeights.data() + kMaxInfluences * i;
    double x[kMaxInfluences][3];
    double v[3] = {0.0, 0.0, 0.0};
    for (int s = 0; s < count; ++s) {
      const double* a = A + 12 * joints[s];
      const double w = weights[s];
      for (int r = 0; r < 3; ++r) {
        x[s][r] = a[4 * r] * vx + a[4 * r + 1] * vy + a[4 * r + 2] * vz + a[4 * r + 3];
        v[r] += w * x[s][r];
      }
    }
    out[3 * i] = v[0], out[3 * i + 1] = v[1], out[3 * i + 2] = v[2];

    if constexpr (kPoseJac) {
      const unsigned full = (1u << count) - 1u;
      double* lever = res.rotationLevers.data();
      for (int e = inf.chainOffsets[i]; e < inf.chainOffsets[i + 1]; ++e) {
        const Eigen::Vector3d& pk = ws.jointPositions[inf.chainJoints[e]];
        const unsigned mask = inf.chainMasks[e];
        const double sw = inf.chainWeights[e];
        double u[3] = {v[0], v[1], v[2]};
        if (mask != full) {
          u[0] = u[1] = u[2] = 0.0;
          for (int s = 0; s < count; ++s) {
            if (mask & (1u << s)) {
              for (int r = 0; r < 3; ++r) u[r] += weights[s] * x[s][r];
            }
          }
        }
        for (int r = 0; r < 3; ++r) lever[3 * e + r] = u[r] - sw * pk[r];
      }
    }

    if constexpr (kShapeJac) {
      if (S == 0) continue;
      // J_beta = M S_i + sum_s w_s C_{j_s} with M = sum_s w_s Q_{j_s}, fused into one pass
      // per row (unused slots point at a zero row with weight 0; M S_i only if kRestShape).
      double M[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      const double* C[kMaxInfluences];
      double wc[kMaxInfluences];
      for (int s = 0; s < kMaxInfluences; ++s) {
        if (s < count) {
          const double w = weights[s];
          if constexpr (kRestShape) {
            const double* a = A + 12 * joints[s];
            for (int r = 0; r < 3; ++r) {
              for (int c = 0; c < 3; ++c) M[3 * r + c] += w * a[4 * r + c];
            }
          }
          C[s] = ws.jointShapeTerms.data() + 3 * S * joints[s];
          wc[s] = w;
        } else {
          C[s] = ws.jointShapeTerms.data() + 3 * S * kJointCount;  // zeros
          wc[s] = 0.0;
        }
      }
      const double* __restrict S0 = kRestShape ? restShapeDirs + 3 * S * i : nullptr;
      const double* __restrict S1 = kRestShape ? S0 + S : nullptr;
      const double* __restrict S2 = kRestShape ? S1 + S : nullptr;
      double* __restrict Jb = res.shapeJacobian.data() + 3 * S * i;
      for (int r = 0; r < 3; ++r) {
        double* __restrict row = Jb + S * r;
        const double m0 = M[3 * r], m1 = M[3 * r + 1], m2 = M[3 * r + 2];
        const double* __restrict C0 = C[0] + S * r;
        const double* __restrict C1 = C[1] + S * r;
        const double* __restrict C2 = C[2] + S * r;
        const double* __restrict C3 = C[3] + S * r;
        const double w0 = wc[0], w1 = wc[1], w2 = wc[2], w3 = wc[3];
        for (int c = 0; c < S; ++c) {
          double sum = 0.0;
          if constexpr (kRestShape) sum = m0 * S0[c] + m1 * S1[c] + m2 * S2[c];
          row[c] = sum + w0 * C0[c] + w1 * C1[c] + w2 * C2[c] + w3 * C3[c];
        }
      }
    }
  }
}

}  // namespace

SkinningModel SkinningModel::prepare(const BodyModel& body) {
  const std::string problem = validateBodyModel(body);
  if (!problem.empty()) throw std::invalid_argument("SkinningModel::prepare: " + problem);
  SkinningModel m;
  const int n = body.vertexCount();
  const int S = body.shapeCount();
  m.vertexCount = n;
  m.shapeCount = S;

  m.templateVertices.resize(3 * n);
  m.shapeDirs.resize(static_cast<std::size_t>(3) * S * n);
  for (int i = 0; i < n; ++i) {
    for (int r = 0; r < 3; ++r) {
      m.templateVertices[3 * i + r] = body.templateVertices[i][r];
      for (int c = 0; c < S; ++c) m.shapeDirs[3 * S * i + S * r + c] = body.shapeDirs(3 * i + r, c);
    }
  }

  m.templateJoints.assign(3 * kJointCount, 0.0);
  m.jointShapeDirs.assign(static_cast<std::size_t>(3) * S * kJointCount, 0.0);
  for (int k = 0; k < kJointCount; ++k) {
    for (const auto& [v, w] : body.jointRegressor[k]) {
      for (int r = 0; r < 3; ++r) {
        m.templateJoints[3 * k + r] += w * m.templateVertices[3 * v + r];
        for (int c = 0; c < S; ++c) {
          m.jointShapeDirs[3 * S * k + S * r + c] += w * m.shapeDirs[3 * S * v + S * r + c];
        }
      }
    }
  }

  for (int i = 0; i < n; ++i) {
    std::array<double, kMaxInfluences> weights;
    for (int s = 0; s < kMaxInfluences; ++s) weights[s] = body.skinWeights[i][s];
    m.appendPoint(body.skinJoints[i], weights);
  }
  return m;
}

void SkinInfluences::appendPoint(const std::array<int, kMaxInfluences>& joints,
                                 const std::array<double, kMaxInfluences>& weights) {
  if (chainOffsets.empty()) chainOffsets.push_back(0);
  const std::size_t base = influenceJoints.size();
  influenceJoints.resize(base + kMaxInfluences, 0);
  influenceWeights.resize(base + kMaxInfluences, 0.0);
  std::uint8_t* slotJoints = influenceJoints.data() + base;
  double* slotWeights = influenceWeights.data() + base;
  int count = 0;
  double total = 0.0;
  for (int s = 0; s < kMaxInfluences; ++s) total += weights[s];
  for (int s = 0; s < kMaxInfluences; ++s) {
    if (weights[s] <= 0.0) continue;
    slotJoints[count] = static_cast<std::uint8_t>(joints[s]);
    slotWeights[count] = weights[s] / total;
    ++count;
  }
  influenceCount.push_back(static_cast<std::uint8_t>(count));
  for (int k = 0; k < kJointCount; ++k) {
    unsigned mask = 0;
    double sum = 0.0;
    for (int s = 0; s < count; ++s) {
      if (inSubtree(slotJoints[s], k)) {
        mask |= 1u << s;
        sum += slotWeights[s];
      }
    }
    if (mask == 0) continue;
    chainJoints.push_back(static_cast<std::uint8_t>(k));
    chainMasks.push_back(static_cast<std::uint8_t>(mask));
    chainWeights.push_back(sum);
  }
  chainOffsets.push_back(static_cast<std::int32_t>(chainJoints.size()));
}

void SkinningResults::resizeResults(int points, int chainEntries, int shapes) {
  const std::size_t n = points;
  const std::size_t S = shapes;
  shapeCount = shapes;
  vertices.assign(3 * n, 0.0);
  rotationLevers.assign(3 * static_cast<std::size_t>(chainEntries), 0.0);
  shapeJacobian.assign(3 * S * n, 0.0);
  computed = 0;
}

Eigen::Matrix3d SkinningResults::rotationJacobian(int entry) const { return -skewMatrix(lever(entry)); }

void SkinningWorkspace::resize(const SkinningModel& model) {
  const std::size_t n = model.vertexCount;
  const std::size_t S = model.shapeCount;
  shape.setZero(static_cast<Eigen::Index>(S));
  restVertices.assign(3 * n, 0.0);
  shapeValid = false;
  posed = false;
  skinTransforms.assign(12 * kJointCount, 0.0);
  jointShapeTerms.assign(3 * S * (kJointCount + 1), 0.0);  // + a zero row (Skinning.cpp)
  jointPositionShapeJacobians.assign(3 * S * kJointCount, 0.0);
  resizeResults(model.vertexCount, model.chainEntryCount(), model.shapeCount);
}

void shapeBody(const SkinningModel& model, const Eigen::Ref<const Eigen::VectorXd>& shape,
               SkinningWorkspace& ws) {
  const int S = model.shapeCount;
  if (shape.size() != 0 && shape.size() != S) {
    throw std::invalid_argument("shapeBody: " + std::to_string(shape.size()) +
                                " shape coefficients for a model with " + std::to_string(S));
  }
  if (ws.vertices.size() != 3 * static_cast<std::size_t>(model.vertexCount) ||
      ws.shape.size() != S) {
    throw std::invalid_argument("shapeBody: workspace not resized for this model");
  }
  const bool zero = shape.size() == 0;
  if (ws.shapeValid && (zero ? ws.shape.isZero(0.0) : ws.shape == shape)) return;
  if (zero) {
    ws.shape.setZero();
  } else {
    ws.shape = shape;
  }
  ws.posed = false;  // the transforms and results of an earlier call are of another shape
  ws.computed = 0;
  const double* beta = ws.shape.data();
  forVertices(model.vertexCount, ws.parallel, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      const double* Si = model.shapeDirs.data() + 3 * S * i;
      for (int r = 0; r < 3; ++r) {
        double sum = model.templateVertices[3 * i + r];
        for (int c = 0; c < S; ++c) sum += Si[S * r + c] * beta[c];
        ws.restVertices[3 * i + r] = sum;
      }
    }
  });
  for (int k = 0; k < kJointCount; ++k) {
    for (int r = 0; r < 3; ++r) {
      double sum = model.templateJoints[3 * k + r];
      for (int c = 0; c < S; ++c) sum += model.jointShapeDirs[3 * S * k + S * r + c] * beta[c];
      ws.restJoints[k][r] = sum;
    }
  }
  ws.shapeValid = true;
}

void skinBody(const SkinningModel& model, const BodyPose& pose,
              const Eigen::Ref<const Eigen::VectorXd>& shape, SkinningWorkspace& ws,
              unsigned outputs) {
  shapeBody(model, shape, ws);
  posedTransforms(model, pose, (outputs & kSkinShapeJacobian) != 0, ws);
  ws.posed = true;
  skinning_detail::skinPoints(model, ws.restVertices.data(), model.shapeDirs.data(), ws,
                              outputs, ws);
}

void denseVertexJacobian(
    const SkinningModel& model, const SkinningWorkspace& ws, int i,
    Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> out) {
  skinning_detail::denseJacobian(model, ws, i, out, "denseVertexJacobian");
}

namespace skinning_detail {

void skinPoints(const SkinInfluences& influences, const double* rest,
                const double* restShapeDirs, const SkinningWorkspace& ws, unsigned outputs,
                SkinningResults& out) {
  const bool poseJac = (outputs & kSkinPoseJacobian) != 0;
  const bool shapeJac = (outputs & kSkinShapeJacobian) != 0;
  const bool restShape = restShapeDirs != nullptr;
  const SkinInfluences& inf = influences;
  const double* dirs = restShapeDirs;
  const int n = static_cast<int>(influences.influenceCount.size());
  // The vertex-only and pose-only loops are one instantiation for every caller (bit for
  // bit the same vertices and levers for the body and a surface bound like it).
  forVertices(n, out.parallel, [&](int begin, int end) {
    if (shapeJac && restShape) {
      if (poseJac) return skinRange<true, true, true>(inf, rest, dirs, ws, out, begin, end);
      return skinRange<false, true, true>(inf, rest, dirs, ws, out, begin, end);
    }
    if (shapeJac) {
      if (poseJac) return skinRange<true, true, false>(inf, rest, dirs, ws, out, begin, end);
      return skinRange<false, true, false>(inf, rest, dirs, ws, out, begin, end);
    }
    if (poseJac) return skinRange<true, false, false>(inf, rest, dirs, ws, out, begin, end);
    return skinRange<false, false, false>(inf, rest, dirs, ws, out, begin, end);
  });
  out.computed = outputs & kSkinAllJacobians;
}

void denseJacobian(const SkinInfluences& influences, const SkinningResults& results, int i,
                   Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> out,
                   const char* caller) {
  const int S = results.shapeCount;
  if (out.cols() != 3 * kJointCount + 3 + S) {
    throw std::invalid_argument(std::string(caller) + ": expected " +
                                std::to_string(3 * kJointCount + 3 + S) + " columns");
  }
  if (results.computed != kSkinAllJacobians) {
    throw std::invalid_argument(std::string(caller) + ": last call lacks Jacobians");
  }
  out.setZero();
  for (int e = influences.chainOffsets[i]; e < influences.chainOffsets[i + 1]; ++e) {
    out.block<3, 3>(0, 3 * influences.chainJoints[e]) = results.rotationJacobian(e);
  }
  out.block<3, 3>(0, 3 * kJointCount).setIdentity();
  if (S > 0) out.rightCols(S) = results.vertexShapeJacobian(i);
}

}  // namespace skinning_detail

Eigen::Matrix3d so3LeftJacobian(const Eigen::Vector3d& w) {
  const double a2 = w.squaredNorm();
  const Eigen::Matrix3d W = skewMatrix(w);
  double c1, c2;  // (1 - cos a) / a^2, (a - sin a) / a^3
  if (a2 < 1e-8) {
    c1 = 0.5 - a2 / 24.0;
    c2 = 1.0 / 6.0 - a2 / 120.0;
  } else {
    const double a = std::sqrt(a2);
    c1 = (1.0 - std::cos(a)) / a2;
    c2 = (a - std::sin(a)) / (a2 * a);
  }
  return Eigen::Matrix3d::Identity() + c1 * W + c2 * W * W;
}

std::array<Eigen::Matrix3d, kJointCount> jointWorldRotations(const BodyPose& pose) {
  std::array<Eigen::Matrix3d, kJointCount> Q;
  for (int k = 0; k < kJointCount; ++k) {  // parents come before their children
    const Eigen::Matrix3d local = axisAngleToMatrix(pose.rotations[k]);
    const int p = kJointParents[k];
    Q[k] = p < 0 ? local : Eigen::Matrix3d(Q[p] * local);
  }
  return Q;
}

Eigen::Matrix3d rotationIncrementPerAxisAngle(const BodyPose& pose, int joint) {
  const Eigen::Matrix3d Jl = so3LeftJacobian(pose.rotations[joint]);
  const int p = kJointParents[joint];
  if (p < 0) return Jl;
  // Q_parent, multiplied root first as skinBody does (the same rounding).
  int chain[kJointCount], n = 0;
  for (int a = p; a >= 0; a = kJointParents[a]) chain[n++] = a;
  Eigen::Matrix3d Qp = axisAngleToMatrix(pose.rotations[chain[n - 1]]);
  for (int c = n - 2; c >= 0; --c) Qp = Qp * axisAngleToMatrix(pose.rotations[chain[c]]);
  return Qp * Jl;
}

void applyPoseIncrement(const double* delta, BodyPose& pose) {
  pose = PoseLinearization::at(pose).apply(delta);  // the map of PoseIncrement.h
}

}  // namespace simulcap
