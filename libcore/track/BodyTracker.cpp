#include "track/BodyTracker.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>

#include "body/BodyMesh.h"

namespace simulcap {

namespace {

PairGates gatesOf(const BodyTrackParams& p) {
  PairGates g;
  g.maxDistanceM = p.dataMaxDistanceM;
  g.occludedM = p.dataOccludedM;
  g.minNormalCos = p.dataMinNormalCos;
  g.visibilityToleranceM = p.visibilityToleranceM;
  g.behindMarginM = p.behindMarginM;
  g.behindMaxM = p.behindMaxM;
  g.behindSigmaM = p.behindSigmaM;
  g.behindSearchPx = p.behindSearchPx;
  return g;
}

RasterOptions culled() {
  RasterOptions o;
  o.cull_back_faces = true;
  return o;
}

}  // namespace

BodyTracker::BodyTracker(const BodyModel& model, const Eigen::VectorXd& shape,
                         const PosePrior* prior, const BodyTrackParams& params,
                         const PinholeCamera& camera)
    : params_(params),
      prior_(prior),
      shape_(shape),
      skin_(SkinningModel::prepare(model)),
      ws_(skin_),
      chainGroups_(ChainGroups::of(skin_)),
      raster_(camera, culled()) {
  cameraMesh_.faces = model.faces;
  cameraMesh_.vertices.resize(model.templateVertices.size());
  hasShapeSpace_ = model.shapeCount() > 0 && !model.shapeDirs.isZero(0.0f);
  dominantJoint_.resize(model.vertexCount());
  for (int i = 0; i < model.vertexCount(); ++i) {
    int best = 0;
    for (int j = 1; j < kMaxInfluences; ++j) {
      if (model.skinWeights[i][j] > model.skinWeights[i][best]) best = j;
    }
    dominantJoint_[i] = model.skinJoints[i][best];
  }
}

std::vector<int> BodyTracker::withUnobserved(std::vector<int> frozen) const {
  if (params_.minObservedPairs <= 0) return frozen;
  std::array<int, kJointCount> count{};
  for (const DataPair& p : data_) ++count[dominantJoint_[p.vertex]];
  for (int k = kJointCount - 1; k > 0; --k) count[kJointParents[k]] += count[k];  // children last
  for (int k = 1; k < kJointCount; ++k) {
    if (count[k] < params_.minObservedPairs &&
        std::find(frozen.begin(), frozen.end(), k) == frozen.end()) {
      frozen.push_back(k);
    }
  }
  return frozen;
}

void BodyTracker::linearise(const DepthObservation& obs, const BodyPose& pose, unsigned outputs) {
  pose_ = pose;
  skinBody(skin_, pose, shape_, ws_, outputs);
  const int n = skin_.vertexCount;
  const Eigen::Matrix3d R = obs.worldToMain.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = obs.worldToMain.topRightCorner<3, 1>();
  for (int i = 0; i < n; ++i) cameraMesh_.vertices[i] = (R * ws_.vertex(i) + t).cast<float>();
  computeVertexNormals(cameraMesh_);
  normals_.resize(3 * n);
  for (int i = 0; i < n; ++i) {
    Eigen::Map<Eigen::Vector3d>(normals_.data() + 3 * i) = R.transpose() * cameraMesh_.normals[i].cast<double>();
  }
  const RasterBuffers& zb = raster_.render(cameraMesh_);
  const PairGates gates = gatesOf(params_);
  data_ = findDataPairs(obs, ws_.vertices, normals_, zb.depth, gates, &visible_);
  depthToModelBegin_ = data_.size();
  if (params_.depthToModelStep > 0) {
    const std::vector<DataPair> back =
        findDepthToModelPairs(obs, ws_.vertices, normals_, gates, params_.depthToModelStep);
    data_.insert(data_.end(), back.begin(), back.end());
  }
  behind_ = findBehindPairs(obs, ws_.vertices, normals_, gates);
}

double BodyTracker::dataResidual(const DataPair& p) const {
  return p.normal.dot(ws_.vertex(p.vertex) - p.point);
}

BodyTrackEnergies BodyTracker::energiesOfPairs(const DepthObservation& obs) const {
  BodyTrackEnergies e;
  for (const DataPair& p : data_) {
    e.data += huber(dataResidual(p), params_.robustScaleM);
  }
  for (const BehindPair& p : behind_) e.behind += (ws_.vertex(p.vertex) - p.target).squaredNorm();
  if (prior_) e.prior = prior_->energy(prior_->select(pose_));
  e.dataPairs = static_cast<int>(data_.size());
  e.behindPairs = static_cast<int>(behind_.size());
  e.visibleVertices = visible_;
  int sampled = 0;  // once per evaluation, not per ICP iteration: only the result reports it
  if (const int step = params_.depthToModelStep; step > 0) {
    for (int v = 0; v < obs.camera.height; v += step)
      for (int u = 0; u < obs.camera.width; u += step) sampled += obs.valid(static_cast<long>(v) * obs.camera.width + u);
  }
  if (sampled > 0) {
    int explained = 0;
    for (std::size_t k = depthToModelBegin_; k < data_.size(); ++k) {
      const Eigen::Vector3d d = ws_.vertex(data_[k].vertex) - data_[k].point;
      explained += d.norm() < 2 * params_.explainedM && std::abs(data_[k].normal.dot(d)) < params_.explainedM;
    }
    e.explainedShare = static_cast<double>(explained) / sampled;
  }
  return e;
}

BodyTrackEnergies BodyTracker::evaluate(const DepthObservation& obs, const BodyPose& pose) {
  linearise(obs, pose, kSkinVertices);  // the energies need no levers
  return energiesOfPairs(obs);
}

BodyPose BodyTracker::iterate(const DepthObservation& obs, BodyPose pose,
                              const std::vector<int>& frozen) {
  PoseNormalEquations ne;
  std::vector<PointRow> rows;
  for (int it = 0; it < params_.icpIterations; ++it) {
    linearise(obs, pose);
    ne.setZero();
    rows.clear();
    for (const DataPair& p : data_) {
      const double e = dataResidual(p);
      double w = 1.0;
      huber(e, params_.robustScaleM, &w);
      rows.push_back({p.vertex, p.normal, e, params_.lambdaData * w});
    }
    const double lb = params_.lambdaBehindAt(it);
    for (const BehindPair& p : behind_) {
      const Eigen::Vector3d e = ws_.vertex(p.vertex) - p.target;
      for (int c = 0; c < 3; ++c) rows.push_back({p.vertex, Eigen::Vector3d::Unit(c), e[c], lb});
    }
    ne.addPointRows(skin_, ws_, chainGroups_, rows);
    const PoseLinearization lin = PoseLinearization::at(pose);
    if (prior_ && params_.lambdaPrior > 0) {
      int k = -1;
      prior_->energy(prior_->select(pose), &k);  // fixed for this iteration
      Eigen::VectorXd r;
      Eigen::MatrixXd J;
      posePriorRows(*prior_, lin, k, r, J);
      ne.addDense(r, J, params_.lambdaPrior);
    }
    const PoseVector x = ne.solve(params_.damping, withUnobserved(frozen));
    pose = lin.apply(x.data());
  }
  return pose;
}

namespace {

/// @brief The joints held at 0: the hands (outside the prior) when asked, plus @p more.
std::vector<int> frozenJoints(const BodyTrackParams& p, std::vector<int> more = {}) {
  if (p.freezeHands) more.insert(more.end(), {22, 23});  // left_hand, right_hand
  return more;
}

}  // namespace

BodyTrackResult BodyTracker::track(const DepthObservation& obs, const BodyPose& start) {
  BodyTrackResult result;
  result.pose = iterate(obs, start, frozenJoints(params_));
  result.iterations = params_.icpIterations;
  result.energies = evaluate(obs, result.pose);
  return result;
}

BodyTrackResult BodyTracker::fit(const DepthObservation& obs, const BodyPose& start, int rounds) {
  std::vector<int> notRoot, notTorso;
  for (int k = 1; k < kJointCount; ++k) {
    notRoot.push_back(k);
    if (k != 1 && k != 2 && k != 3 && k != 6 && k != 9) notTorso.push_back(k);  // hips, spine
  }
  BodyPose pose;
  {
    struct Restore {  // the wider gates for the root stage only, also on an exception
      BodyTrackParams& params;
      const BodyTrackParams keep;
      ~Restore() { params = keep; }
    } restore{params_, params_};
    params_.dataMaxDistanceM = std::max(params_.dataMaxDistanceM, params_.coarseMaxDistanceM);
    params_.behindMaxM = std::max(params_.behindMaxM, params_.coarseMaxDistanceM);
    pose = iterate(obs, start, frozenJoints(params_, notRoot));
  }
  pose = iterate(obs, pose, frozenJoints(params_, notTorso));
  for (int r = 0; r < rounds; ++r) pose = iterate(obs, pose, frozenJoints(params_));
  BodyTrackResult result;
  result.pose = pose;
  result.iterations = (2 + rounds) * params_.icpIterations;
  result.energies = evaluate(obs, pose);
  return result;
}

double BodyTracker::energyOnPairs(const SkinningResults& skinned, const Eigen::VectorXd& shape) const {
  double e = 0.0;
  for (const DataPair& p : data_) {
    e += params_.lambdaData * huber(p.normal.dot(skinned.vertex(p.vertex) - p.point), params_.robustScaleM);
  }
  const double lb = params_.lambdaBehindAt(params_.icpIterations - 1);
  for (const BehindPair& p : behind_) e += lb * (skinned.vertex(p.vertex) - p.target).squaredNorm();
  return e + params_.lambdaShape * shape.squaredNorm();
}

namespace {

/// @brief Stature (highest minus lowest rest vertex) of @p model at @p shape (shapeBody's
/// rest vertices, in @p ws).
double statureAt(const SkinningModel& model, const Eigen::VectorXd& shape, SkinningWorkspace& ws) {
  shapeBody(model, shape, ws);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int i = 0; i < model.vertexCount; ++i) lo = std::min(lo, ws.restVertices[3 * i + 1]), hi = std::max(hi, ws.restVertices[3 * i + 1]);
  return hi - lo;
}

/// @brief The height above the floor (world y = 0) of the observation's top: the 10th
/// highest point (a few noisy points above the head do not count).
double observedTop(const DepthObservation& obs) {
  std::vector<float> y;
  y.reserve(static_cast<std::size_t>(obs.pointCount));
  for (std::size_t i = 0; i < obs.depth.size(); ++i) {
    if (obs.valid(i)) y.push_back(obs.points[i].y());
  }
  if (y.empty()) return 0.0;
  const std::size_t k = std::min<std::size_t>(9, y.size() - 1);
  std::nth_element(y.begin(), y.begin() + static_cast<long>(k), y.end(), std::greater<float>());
  return y[k];
}

}  // namespace

void BodyTracker::initialiseStature(const DepthObservation& obs) {
  const int S = skin_.shapeCount;
  if (shape_.size() != S) shape_ = Eigen::VectorXd::Zero(S);
  SkinningWorkspace ws(skin_);
  const double top = observedTop(obs), base = statureAt(skin_, shape_, ws);
  if (!(top > 0.5 * base && top < 1.5 * base)) return;  // not a person standing on the floor
  Eigen::VectorXd s(S);  // d stature / d beta_c, central differences (stature is piecewise linear)
  for (int c = 0; c < S; ++c) {
    Eigen::VectorXd up = shape_, down = shape_;
    up[c] += 0.5, down[c] -= 0.5;
    s[c] = statureAt(skin_, up, ws) - statureAt(skin_, down, ws);
  }
  if (!(s.squaredNorm() > 1e-12)) return;
  shape_ += (top - base) / s.squaredNorm() * s;  // the smallest change giving the stature
  shape_ = shape_.cwiseMax(-params_.shapeLimitSd).cwiseMin(params_.shapeLimitSd);
}

BodyTrackResult BodyTracker::initialise(const DepthObservation& obs, int rounds) {
  return hasShapeSpace_ ? fitWithShape(obs, aPose(45.0)) : fit(obs, aPose(45.0), rounds);
}

BodyTrackResult BodyTracker::fitWithShape(const DepthObservation& obs, const BodyPose& start) {
  if (!hasShapeSpace_ || params_.shapeIterations <= 0) return fit(obs, start);
  initialiseStature(obs);
  BodyTrackResult result = fit(obs, start);
  const int S = skin_.shapeCount, D = kPoseDofs + S;
  BodyPose pose = result.pose;
  SkinningWorkspace trial(skin_);
  double mu = 1e-4;
  int steps = 0;
  for (; steps < params_.shapeIterations; ++steps) {
    linearise(obs, pose, kSkinAllJacobians);
    // Dense rows over (pose increments, shape): a first-frame solve, not the per-frame path.
    // No pose prior here: on clean renders it pulled the A-pose 4.5 mm off and the shape
    // followed it (every coefficient off by the same 0.2-0.8 sd); the data alone fit the
    // pose to 1 mm. The pose prior returns in the per-frame tracking after this.
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(D, D);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(D), row(D);
    auto addRow = [&](int i, const Eigen::Vector3d& a, double e, double w) {
      row.head<kPoseDofs>() = pointRow(skin_, ws_, i, a);
      row.tail(S) = ws_.vertexShapeJacobian(i).transpose() * a;
      H.selfadjointView<Eigen::Lower>().rankUpdate(row, w);
      g.noalias() += w * e * row;
    };
    for (const DataPair& p : data_) {
      const double e = dataResidual(p);
      double w = 1.0;
      huber(e, params_.robustScaleM, &w);
      addRow(p.vertex, p.normal, e, params_.lambdaData * w);
    }
    const double lb = params_.lambdaBehindAt(params_.icpIterations - 1);
    for (const BehindPair& p : behind_) {
      const Eigen::Vector3d e = ws_.vertex(p.vertex) - p.target;
      for (int c = 0; c < 3; ++c) addRow(p.vertex, Eigen::Vector3d::Unit(c), e[c], lb);
    }
    H = H.selfadjointView<Eigen::Lower>();
    H.bottomRightCorner(S, S).diagonal().array() += params_.lambdaShape;
    g.tail(S) += params_.lambdaShape * shape_;
    std::vector<bool> held(static_cast<std::size_t>(D), false);
    for (int k : withUnobserved(frozenJoints(params_))) held[3 * k] = held[3 * k + 1] = held[3 * k + 2] = true;
    const PoseLinearization lin = PoseLinearization::at(pose);
    const double e0 = energyOnPairs(ws_, shape_);
    bool accepted = false;
    for (int attempt = 0; attempt < 8 && !accepted; ++attempt, mu *= 4.0) {
      Eigen::MatrixXd A = H;
      Eigen::VectorXd b = -g;
      for (int c = 0; c < D; ++c) {
        A(c, c) += mu * A(c, c) + 1e-12;
        if (held[c]) A.row(c).setZero(), A.col(c).setZero(), A(c, c) = 1.0, b[c] = 0.0;
      }
      Eigen::VectorXd x = A.ldlt().solve(b);
      const double largest = x.tail(S).cwiseAbs().maxCoeff();
      if (largest > params_.shapeStepSd) x *= params_.shapeStepSd / largest;  // trust region
      const BodyPose candidate = lin.apply(x.data());
      const Eigen::VectorXd beta =
          (shape_ + x.tail(S)).cwiseMax(-params_.shapeLimitSd).cwiseMin(params_.shapeLimitSd);
      skinBody(skin_, candidate, beta, trial, kSkinVertices);
      if (energyOnPairs(trial, beta) < e0) {
        pose = candidate, shape_ = beta, accepted = true;
        mu = std::max(mu / 16.0, 1e-8);  // undo this attempt's growth, then shrink
      }
    }
    if (!accepted) break;  // no descent on these pairs: converged
  }
  result.pose = pose;  // not re-tracked with the prior: it would pull the pose off again
  result.iterations += steps;
  result.energies = evaluate(obs, pose);
  return result;
}

}  // namespace simulcap
