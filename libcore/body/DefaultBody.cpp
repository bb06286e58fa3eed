#include "body/DefaultBody.h"

#include <tbb/parallel_for.h>
#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include "body/DefaultBodyAnatomy.h"
#include "body/DefaultBodyMesh.h"
#include "mesh/MeshChecks.h"

namespace simulcap {

namespace {

using default_body::Anatomy;
using default_body::kShapeCount;
using Eigen::Vector3d;
using SparseMatrix = Eigen::SparseMatrix<double>;

// Units: one population standard deviation; the figures are measured on the model (mean:
// stature 1.70 m, volume 60 l, waist girth 72 cm, chest girth 89 cm, hip breadth 35 cm).
const std::array<DefaultBodyShapeParameter, 10> kShapeParameters = {{
    {"height", "stature +7.0 cm, the whole body scaled isometrically (x1.041)"},
    {"weight", "soft tissue: volume +12% (about +7 kg), waist girth +7.5 cm, stature kept"},
    {"shoulder_width", "shoulder joint distance (biacromial breadth) +1.9 cm"},
    {"hip_width", "hip breadth +1.9 cm (pelvis x1.07, hip joints apart)"},
    {"chest", "chest girth +5.9 cm"},
    {"waist", "waist girth +7.2 cm"},
    {"arm_length", "shoulder to wrist +2.5 cm (x1.05)"},
    {"leg_length", "ankle to hip joint +2.7 cm (x1.035); the upper body moves up"},
    {"torso_length", "pelvis to neck +2.2 cm (x1.047 above the hip joints)"},
    {"head_size", "head scaled x1.035 about the chin (stature +0.8 cm)"},
}};

/// @brief Limb-weight smoothing length of the shape map (metres).
constexpr double kShapeSmoothing = 0.02;
/// @brief Baran and Popovic's c in H = c / d^2: below 1 the weights spread further than the
/// distance to the bone (smoother joints, a little more overlap).
constexpr double kHeatContrast = 1.0;
/// @brief Smoothing length of the leg side field that keeps the legs' weights apart.
constexpr double kSideSmoothing = 0.05;
/// @brief Skin weights below this are removed (continuously, by subtraction).
constexpr double kWeightFloor = 0.03;
/// @brief Vertices below this height (mean shape) owned by the torso are labelled pelvis.
constexpr double kPelvisLevel = 1.0;

struct Geometry {
  std::vector<Vector3d> v;
  std::vector<Vec3i> f;
  std::vector<Vector3d> normals;
  SparseMatrix stiffness;  ///< cotangent Laplacian K (positive semi-definite)
  Eigen::VectorXd mass;    ///< lumped (one third of the incident areas)
};

void buildOperators(Geometry& g) {
  const int n = static_cast<int>(g.v.size());
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(g.f.size() * 12);
  g.mass = Eigen::VectorXd::Zero(n);
  g.normals.assign(n, Vector3d::Zero());
  for (const Vec3i& f : g.f) {
    const Vector3d& a = g.v[f[0]];
    const Vector3d& b = g.v[f[1]];
    const Vector3d& c = g.v[f[2]];
    const Vector3d cr = (b - a).cross(c - a);
    const double area = 0.5 * cr.norm();
    for (int k = 0; k < 3; ++k) {
      g.mass[f[k]] += area / 3.0;
      g.normals[f[k]] += cr;
    }
    for (int k = 0; k < 3; ++k) {
      const int i = f[k], j = f[(k + 1) % 3], o = f[(k + 2) % 3];
      const Vector3d e1 = g.v[i] - g.v[o], e2 = g.v[j] - g.v[o];
      const double cot = e1.dot(e2) / std::max(e1.cross(e2).norm(), 1e-12);
      const double w = 0.5 * cot;
      trip.emplace_back(i, j, -w);
      trip.emplace_back(j, i, -w);
      trip.emplace_back(i, i, w);
      trip.emplace_back(j, j, w);
    }
  }
  for (Vector3d& nv : g.normals) nv.normalize();
  g.stiffness.resize(n, n);
  g.stiffness.setFromTriplets(trip.begin(), trip.end());
}

SparseMatrix diagonal(const Eigen::VectorXd& d) {
  SparseMatrix m(d.size(), d.size());
  std::vector<Eigen::Triplet<double>> t;
  for (Eigen::Index i = 0; i < d.size(); ++i) t.emplace_back(i, i, d[i]);
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

/// @brief Solves A X = B for symmetric positive definite A (sparse Cholesky).
Eigen::MatrixXd solveSpd(const SparseMatrix& A, const Eigen::MatrixXd& B) {
  Eigen::SimplicialLDLT<SparseMatrix> ldlt(A);
  if (ldlt.info() != Eigen::Success) throw std::runtime_error("default body: LDLT failed");
  return ldlt.solve(B);
}

/// @brief True if the straight segment a -> b stays inside the body (sampled).
bool insideSegment(const Anatomy& an, const Vector3d& a, const Vector3d& b, double step) {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  for (int s = 0; s <= n; ++s) {
    if (default_body::bodyDistance(an, a + (b - a) * (double(s) / n)) > 0.0) return false;
  }
  return true;
}

double segmentDistance(const Vector3d& p, const Vector3d& a, const Vector3d& b, Vector3d* closest) {
  const Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-16), 0.0, 1.0);
  const Vector3d c = a + t * ab;
  if (closest) *closest = c;
  return (p - c).norm();
}

struct Bone {
  int joint;
  Vector3d a, b;
};

/// @brief The bone segments whose rotation each joint drives: joint -> each child
/// (spine3 -> neck only, the collars have their own), leaves -> an end point.
std::vector<Bone> skeletonBones(const JointPositions& j) {
  std::vector<Bone> bones;
  for (int c = 1; c < kJointCount; ++c) {
    const int p = kJointParents[c];
    if (p == kSpine3 && c != kNeck) continue;
    bones.push_back({p, j[p], j[c]});
  }
  const double s = (j[kHead].y() - j[kNeck].y()) / 0.095;  // stature-ish scale
  bones.push_back({kHead, j[kHead], j[kHead] + s * Vector3d(0, 0.115, 0)});
  bones.push_back({kLeftHand, j[kLeftHand], j[kLeftHand] + s * Vector3d(0.075, 0, 0)});
  bones.push_back({kRightHand, j[kRightHand], j[kRightHand] + s * Vector3d(-0.075, 0, 0)});
  bones.push_back({kLeftFoot, j[kLeftFoot], j[kLeftFoot] + s * Vector3d(0.005, 0, 0.055)});
  // The thumb moves with the wrist (SMPL has no thumb joint).
  for (const int side : {1, -1}) {
    const int wrist = side > 0 ? kLeftWrist : kRightWrist;
    const Vector3d base = j[wrist] + s * Vector3d(side * 0.025, -0.007, 0.03);
    bones.push_back({wrist, base, base + s * Vector3d(side * 0.055, -0.005, 0.045)});
  }
  bones.push_back({kRightFoot, j[kRightFoot], j[kRightFoot] + s * Vector3d(-0.005, 0, 0.055)});
  return bones;
}

/// @brief Bone heat (Baran and Popovic 2007): (K + M H) w_j = M H p_j, H_ii = 1 / d_i^2
/// with d_i the distance to the nearest bone visible from vertex i through the body.
Eigen::MatrixXd boneHeat(const Geometry& g, const Anatomy& an) {
  const int n = static_cast<int>(g.v.size());
  const std::vector<Bone> bones = skeletonBones(an.joints);
  Eigen::VectorXd H = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n, kJointCount);
  tbb::parallel_for(0, n, [&](int i) {
    const Vector3d inset = g.v[i] - 0.004 * g.normals[i];
    std::vector<std::pair<double, int>> order;
    std::vector<Vector3d> closest(bones.size());
    for (std::size_t b = 0; b < bones.size(); ++b) {
      order.emplace_back(segmentDistance(g.v[i], bones[b].a, bones[b].b, &closest[b]),
                         static_cast<int>(b));
    }
    std::sort(order.begin(), order.end());
    double dMin = -1.0;
    std::vector<int> hits;
    for (const auto& [d, b] : order) {
      if (dMin > 0.0 && d > dMin * 1.0001) break;
      if (!insideSegment(an, inset, closest[b], 0.004)) continue;
      if (dMin < 0.0) dMin = d;
      hits.push_back(b);
    }
    if (hits.empty()) return;  // H = 0: the weights come from the neighbours
    H[i] = kHeatContrast / (dMin * dMin);
    for (int b : hits) P(i, bones[b].joint) += 1.0 / static_cast<double>(hits.size());
  });
  const Eigen::VectorXd mh = g.mass.cwiseProduct(H);
  const SparseMatrix A = g.stiffness + diagonal(mh);
  return solveSpd(A, mh.asDiagonal() * P);
}

/// @brief Limb weights of the shape map: the nearest limb of each vertex, diffused over
/// the surface ((M + s^2 K) W = M P), small weights dropped, renormalised.
std::vector<std::vector<std::pair<int, double>>> shapeMapWeights(const Geometry& g,
                                                                 const std::vector<int>& owner,
                                                                 int limbs) {
  const int n = static_cast<int>(g.v.size());
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n, limbs);
  for (int i = 0; i < n; ++i) P(i, owner[i]) = 1.0;
  const SparseMatrix A = diagonal(g.mass) + kShapeSmoothing * kShapeSmoothing * g.stiffness;
  const Eigen::MatrixXd W = solveSpd(A, g.mass.asDiagonal() * P);
  std::vector<std::vector<std::pair<int, double>>> out(n);
  for (int i = 0; i < n; ++i) {
    double sum = 0.0;
    for (int l = 0; l < limbs; ++l) {
      if (W(i, l) > 0.01) out[i].emplace_back(l, W(i, l)), sum += W(i, l);
    }
    if (out[i].empty()) out[i].emplace_back(owner[i], sum = 1.0);
    for (auto& [l, w] : out[i]) w /= sum;
  }
  return out;
}

std::vector<Vector3d> mapVertices(const std::vector<Vector3d>& v, const Anatomy& from,
                                  const Anatomy& to,
                                  const std::vector<std::vector<std::pair<int, double>>>& w) {
  std::vector<Vector3d> out(v.size());
  tbb::parallel_for(std::size_t(0), v.size(), [&](std::size_t i) {
    Vector3d p = Vector3d::Zero();
    for (const auto& [l, wl] : w[i])
      p += wl * default_body::mapPoint(from.limbs[l], to.limbs[l], v[i]);
    out[i] = p;
  });
  return out;
}

/// @brief Weights >= 0 minimising |A w - b|^2 + alpha |w - uniform|^2 subject to C w = d
/// (a small active-set loop: the most negative weight is fixed at zero until none is).
Eigen::VectorXd constrainedWeights(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                   const Eigen::MatrixXd& C, const Eigen::VectorXd& d,
                                   double alpha) {
  const int m = static_cast<int>(A.cols());
  std::vector<int> freeVars(m);
  std::iota(freeVars.begin(), freeVars.end(), 0);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(m);
  while (!freeVars.empty()) {
    const int k = static_cast<int>(freeVars.size()), c = static_cast<int>(C.rows());
    Eigen::MatrixXd Af(A.rows(), k), Cf(c, k);
    for (int j = 0; j < k; ++j) Af.col(j) = A.col(freeVars[j]), Cf.col(j) = C.col(freeVars[j]);
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(k + c, k + c);
    kkt.topLeftCorner(k, k) = 2.0 * (Af.transpose() * Af);
    kkt.topLeftCorner(k, k).diagonal().array() += 2.0 * alpha;
    kkt.topRightCorner(k, c) = Cf.transpose();
    kkt.bottomLeftCorner(c, k) = Cf;
    Eigen::VectorXd rhs(k + c);
    rhs.head(k) = 2.0 * (Af.transpose() * b) + Eigen::VectorXd::Constant(k, 2.0 * alpha / m);
    rhs.tail(c) = d;
    const Eigen::VectorXd x = kkt.fullPivLu().solve(rhs);
    Eigen::Index worst;
    const double mn = x.head(k).minCoeff(&worst);
    if (mn >= 0.0) {
      w.setZero();
      for (int j = 0; j < k; ++j) w[freeVars[j]] = x[j];
      return w;
    }
    freeVars.erase(freeVars.begin() + worst);
  }
  throw std::runtime_error("default body: no non-negative joint regressor weights");
}

/// @brief Joint regressor rows: for each joint the nearest few vertices in each of 26
/// directions (seen through the body), weights reproducing the rest joint exactly and
/// the generator's joint shape derivatives in the least-squares sense.
std::array<std::vector<std::pair<int, float>>, kJointCount> jointRegressor(
    const Geometry& g, const Anatomy& an, const Eigen::MatrixXd& shapeDirs,
    const std::array<Eigen::Matrix<double, 3, kShapeCount>, kJointCount>& jointDirs) {
  std::vector<Vector3d> dirs;
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z)
        if (x || y || z) dirs.push_back(Vector3d(x, y, z).normalized());
  constexpr int kPerBin = 3;
  constexpr double kRadius = 0.16;
  std::array<std::vector<std::pair<int, float>>, kJointCount> rows;
  tbb::parallel_for(0, kJointCount, [&](int j) {
    const Vector3d J = an.joints[j];
    std::vector<std::vector<std::pair<double, int>>> bins(dirs.size());
    for (int i = 0; i < static_cast<int>(g.v.size()); ++i) {
      const Vector3d r = g.v[i] - J;
      const double dist = r.norm();
      if (dist > kRadius || dist < 1e-6) continue;
      int best = 0;
      for (std::size_t k = 1; k < dirs.size(); ++k) {
        if (dirs[k].dot(r) > dirs[best].dot(r)) best = static_cast<int>(k);
      }
      bins[best].emplace_back(dist, i);
    }
    std::vector<int> cand;
    for (auto& bin : bins) {
      std::sort(bin.begin(), bin.end());
      int taken = 0;
      for (const auto& [dist, i] : bin) {
        if (taken == kPerBin) break;
        if (!insideSegment(an, J, g.v[i] - 0.004 * g.normals[i], 0.004)) continue;
        cand.push_back(i);
        ++taken;
      }
    }
    std::sort(cand.begin(), cand.end());
    const int m = static_cast<int>(cand.size());
    Eigen::MatrixXd A(3 * kShapeCount, m), C(4, m);
    Eigen::VectorXd b(3 * kShapeCount), d(4);
    for (int k = 0; k < m; ++k) {
      for (int c = 0; c < kShapeCount; ++c) {
        A.block<3, 1>(3 * c, k) = shapeDirs.block<3, 1>(3 * cand[k], c);
      }
      C.block<3, 1>(0, k) = g.v[cand[k]];
      C(3, k) = 1.0;
    }
    for (int c = 0; c < kShapeCount; ++c) b.segment<3>(3 * c) = jointDirs[j].col(c);
    d.head<3>() = J;
    d[3] = 1.0;
    const Eigen::VectorXd w = constrainedWeights(A, b, C, d, 1e-3);
    for (int k = 0; k < m; ++k) {
      if (w[k] > 1e-7) rows[j].emplace_back(cand[k], static_cast<float>(w[k]));
    }
  });
  return rows;
}

}  // namespace

const std::array<DefaultBodyShapeParameter, 10>& defaultBodyShapeParameters() {
  return kShapeParameters;
}

JointPositions defaultBodyGeneratorJoints(const Eigen::VectorXd& beta) {
  return default_body::buildAnatomy(beta).joints;
}

BodyModel makeDefaultBody(const DefaultBodyOptions& options) {
  const Anatomy mean = default_body::buildAnatomy({});
  std::vector<default_body::RefineRegion> refine;
  if (options.handEdgeLength > 0.0 && options.targetEdgeLength > 0.0) {
    for (const default_body::Limb& l : mean.limbs) {
      if (l.part != BodyPart::kLeftHand && l.part != BodyPart::kRightHand) continue;
      const Vector3d pad = Vector3d::Constant(0.01);
      refine.push_back({l.boxMin - pad, l.boxMax + pad, options.handEdgeLength});
    }
  }
  default_body::BodySurface surface = default_body::meshAnatomy(
      mean, options.voxelSize, options.targetEdgeLength, options.remeshIterations, refine);

  Geometry g;
  g.v = std::move(surface.vertices);
  g.f = std::move(surface.faces);
  const int n = static_cast<int>(g.v.size());
  tbb::parallel_for(0, n, [&](int i) { g.v[i] = default_body::projectToSurface(mean, g.v[i]); });
  if (const std::string problem = closedManifoldProblem(n, g.f); !problem.empty()) {
    throw std::runtime_error("default body: mesh is not a closed manifold: " + problem);
  }
  {
    std::vector<Vec3f> vf(n);
    for (int i = 0; i < n; ++i) vf[i] = g.v[i].cast<float>();
    if (meshSelfIntersects(vf, g.f)) {
      throw std::runtime_error("default body: the mesh intersects itself (options too coarse?)");
    }
  }
  buildOperators(g);

  // Shape map: limb weights per vertex, then central differences over +-1 sd.
  std::vector<int> owner(n);
  tbb::parallel_for(0, n, [&](int i) { default_body::bodyDistance(mean, g.v[i], &owner[i]); });
  const int limbs = static_cast<int>(mean.limbs.size());
  const auto limbWeights = shapeMapWeights(g, owner, limbs);
  Eigen::MatrixXd shapeDirs(3 * n, kShapeCount);
  std::array<Eigen::Matrix<double, 3, kShapeCount>, kJointCount> jointDirs;
  for (int c = 0; c < kShapeCount; ++c) {
    Eigen::VectorXd plus = Eigen::VectorXd::Zero(kShapeCount), minus = plus;
    plus[c] = 1.0;
    minus[c] = -1.0;
    const Anatomy ap = default_body::buildAnatomy(plus), am = default_body::buildAnatomy(minus);
    const std::vector<Vector3d> vp = mapVertices(g.v, mean, ap, limbWeights);
    const std::vector<Vector3d> vm = mapVertices(g.v, mean, am, limbWeights);
    for (int i = 0; i < n; ++i) shapeDirs.block<3, 1>(3 * i, c) = 0.5 * (vp[i] - vm[i]);
    for (int j = 0; j < kJointCount; ++j) jointDirs[j].col(c) = 0.5 * (ap.joints[j] - am.joints[j]);
  }

  BodyModel model;
  model.name = "simulcap-default";
  model.templateVertices.resize(n);
  for (int i = 0; i < n; ++i) model.templateVertices[i] = g.v[i].cast<float>();
  model.faces = g.f;
  model.shapeDirs = shapeDirs.cast<float>();
  for (const auto& p : kShapeParameters) model.shapeNames.emplace_back(p.name);

  // Body parts: the dominant limb after diffusion (torso split at the pelvis level).
  model.partLabels.resize(n);
  for (int i = 0; i < n; ++i) {
    const auto& w = limbWeights[i];
    const int l = std::max_element(w.begin(), w.end(), [](const auto& a, const auto& b) {
                    return a.second < b.second;
                  })->first;
    BodyPart part = mean.limbs[l].part;
    if (part == BodyPart::kTorso && g.v[i].y() < kPelvisLevel) part = BodyPart::kPelvis;
    model.partLabels[i] = part;
  }

  // Skinning: bone heat, four largest influences, renormalised.
  Eigen::MatrixXd heat = boneHeat(g, mean);
  // Heat still creeps around the crotch from one inner thigh to the other. A smooth side
  // field s in [-1, 1] (+1 on the left leg, -1 on the right, x / 8 cm on the torso,
  // diffused over ~5 cm of surface) fades the other leg's joints out: keep = 1 - smoothstep(0.1,
  // 0.6, +-s), so both hips share the crotch itself and the inner thighs below it follow their own
  // leg.
  {
    Eigen::VectorXd side = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) {
      const BodyPart p = mean.limbs[owner[i]].part;
      if (p == BodyPart::kLeftThigh || p == BodyPart::kLeftShin || p == BodyPart::kLeftFoot) {
        side[i] = 1.0;
      } else if (p == BodyPart::kRightThigh || p == BodyPart::kRightShin ||
                 p == BodyPart::kRightFoot) {
        side[i] = -1.0;
      } else if (p == BodyPart::kTorso) {
        side[i] = std::clamp(g.v[i].x() / 0.08, -1.0, 1.0);  // the pelvis's own side
      }
    }
    const SparseMatrix A = diagonal(g.mass) + kSideSmoothing * kSideSmoothing * g.stiffness;
    side = solveSpd(A, g.mass.cwiseProduct(side));
    auto fade = [](double s) {
      const double t = std::clamp((s - 0.1) / 0.5, 0.0, 1.0);
      return 1.0 - t * t * (3.0 - 2.0 * t);
    };
    for (int i = 0; i < n; ++i) {
      for (int j : {kLeftHip, kLeftKnee, kLeftAnkle, kLeftFoot}) heat(i, j) *= fade(-side[i]);
      for (int j : {kRightHip, kRightKnee, kRightAnkle, kRightFoot}) heat(i, j) *= fade(side[i]);
    }
  }
  model.skinJoints.resize(n);
  model.skinWeights.resize(n);
  for (int i = 0; i < n; ++i) {
    std::array<std::pair<double, int>, kJointCount> wj;
    for (int j = 0; j < kJointCount; ++j) wj[j] = {std::max(heat(i, j), 0.0), j};
    std::partial_sort(wj.begin(), wj.begin() + kMaxInfluences + 1, wj.end(),
                      [](const auto& a, const auto& b) {
                        return a.first > b.first || (a.first == b.first && a.second < b.second);
                      });
    // Subtracting the fifth largest weight keeps the truncation continuous: a joint enters
    // or leaves the four influences exactly where its weight equals the fifth one.
    const double cut = std::max(wj[kMaxInfluences].first, kWeightFloor);
    double sum = 0.0;
    for (int s = 0; s < kMaxInfluences; ++s) {
      wj[s].first = std::max(wj[s].first - cut, 0.0);  // the sum is taken after masking
      sum += wj[s].first;
    }
    if (sum <= 0.0) throw std::runtime_error("default body: vertex without skin weights");
    for (int s = 0; s < kMaxInfluences; ++s) {
      model.skinJoints[i][s] = wj[s].first > 0.0 ? wj[s].second : 0;
      model.skinWeights[i][s] = static_cast<float>(wj[s].first / sum);
    }
  }

  model.jointRegressor = jointRegressor(g, mean, shapeDirs, jointDirs);
  return model;
}

}  // namespace simulcap
