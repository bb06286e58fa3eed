#include "track/BodyTracker.h"

#include <algorithm>
#include <cmath>

namespace simulcap {

namespace {

PairGates gatesOf(const BodyTrackParams& p) {
  PairGates g;
  g.maxDistanceM = p.dataMaxDistanceM;
  g.minNormalCos = p.dataMinNormalCos;
  g.visibilityToleranceM = p.visibilityToleranceM;
  g.behindMarginM = p.behindMarginM;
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
      raster_(camera, culled()) {
  cameraMesh_.faces = model.faces;
  cameraMesh_.vertices.resize(model.templateVertices.size());
}

void BodyTracker::linearise(const DepthObservation& obs, const BodyPose& pose) {
  pose_ = pose;
  skinBody(skin_, pose, shape_, ws_, kSkinPoseJacobian);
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
  if (params_.depthToModelStep > 0) {
    const std::vector<DataPair> back =
        findDepthToModelPairs(obs, ws_.vertices, normals_, gates, params_.depthToModelStep);
    data_.insert(data_.end(), back.begin(), back.end());
  }
  behind_ = findBehindPairs(obs, ws_.vertices, gates);
}

BodyTrackEnergies BodyTracker::energiesOfPairs() const {
  BodyTrackEnergies e;
  for (const DataPair& p : data_) {
    e.data += huber(p.normal.dot(ws_.vertex(p.vertex) - p.point), params_.robustScaleM);
  }
  for (const BehindPair& p : behind_) e.behind += (ws_.vertex(p.vertex) - p.target).squaredNorm();
  if (prior_) e.prior = prior_->energy(prior_->select(pose_));
  e.dataPairs = static_cast<int>(data_.size());
  e.behindPairs = static_cast<int>(behind_.size());
  e.visibleVertices = visible_;
  return e;
}

BodyTrackEnergies BodyTracker::evaluate(const DepthObservation& obs, const BodyPose& pose) {
  linearise(obs, pose);
  return energiesOfPairs();
}

BodyPose BodyTracker::iterate(const DepthObservation& obs, BodyPose pose,
                              const std::vector<int>& frozen) {
  PoseNormalEquations ne;
  for (int it = 0; it < params_.icpIterations; ++it) {
    linearise(obs, pose);
    ne.setZero();
    for (const DataPair& p : data_) {
      const double e = p.normal.dot(ws_.vertex(p.vertex) - p.point);
      double w = 1.0;
      huber(e, params_.robustScaleM, &w);
      ne.addPointRow(skin_, ws_, p.vertex, p.normal, e, params_.lambdaData * w);
    }
    const double lb = params_.lambdaBehindAt(it);
    for (const BehindPair& p : behind_) {
      ne.addPointVector(skin_, ws_, p.vertex, ws_.vertex(p.vertex) - p.target, lb);
    }
    const PoseLinearization lin = PoseLinearization::at(pose);
    if (prior_ && params_.lambdaPrior > 0) {
      int k = -1;
      prior_->energy(prior_->select(pose), &k);  // fixed for this iteration
      Eigen::VectorXd r;
      Eigen::MatrixXd J;
      posePriorRows(*prior_, lin, k, r, J);
      ne.addDense(r, J, params_.lambdaPrior);
    }
    const PoseVector x = ne.solve(params_.damping, frozen);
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
    struct Restore {  // the wider gate for the root stage only, also on an exception
      BodyTrackParams& params;
      const BodyTrackParams keep;
      ~Restore() { params = keep; }
    } restore{params_, params_};
    params_.dataMaxDistanceM = std::max(params_.dataMaxDistanceM, params_.coarseMaxDistanceM);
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

}  // namespace simulcap
