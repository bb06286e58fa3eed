#include "synth/GroundTruthCloth.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace simulcap {

namespace {

TriMesh slice(const std::vector<Vec3f>& x, const TriMesh& rest, int offset) {
  TriMesh m;
  m.vertices.assign(x.begin() + offset, x.begin() + offset + rest.vertices.size());
  m.faces = rest.faces;
  computeVertexNormals(m);
  return m;
}

}  // namespace

GroundTruthCloth::GroundTruthCloth(const BodyModel& body, const GroundTruthClothOptions& options)
    : model_(body), options_(options), skin_(SkinningModel::prepare(body)), ws_(skin_) {
  GarmentOptions g;
  g.edgeLength = options.edgeM;
  const Eigen::VectorXd beta = Eigen::VectorXd::Zero(body.shapeCount());
  upperRest_ = makeGarment(body, beta, options.upper, g);
  lowerRest_ = makeGarment(body, beta, options.lower, g);
  TriMesh both = upperRest_;
  appendMesh(both, lowerRest_);
  binding_ = bindGarmentToBody(body, beta, both, options.dressing.weightSmoothingIterations);
  solver_ = std::make_unique<ClothSolver>(
      ClothModel::fromMesh(both, options.params.arealDensity(), "ground-truth garments"),
      options.params);
  solver_->setGravityDirection(Vec3f(0, -1, 0));  // the body frame: y up, floor y = 0
  if (options.waistband) {
    // The lower garment's boundary loop with the highest mean height is its waist.
    const int offset = static_cast<int>(upperRest_.vertices.size());
    double bestY = -1e9;
    for (const std::vector<int>& loop : meshBoundaryLoops(lowerRest_)) {
      double y = 0.0;
      for (int v : loop) y += lowerRest_.vertices[v].y();
      y /= static_cast<double>(loop.size());
      if (y > bestY) {
        bestY = y;
        waistband_.clear();
        for (int v : loop) waistband_.push_back(v + offset);
      }
    }
    std::sort(waistband_.begin(), waistband_.end());
    waistband_.erase(std::unique(waistband_.begin(), waistband_.end()), waistband_.end());
  }
}

void GroundTruthCloth::poseBody(const BodyPose& pose) {
  skinBody(skin_, pose, Eigen::VectorXd(), ws_);
  bodyMesh_.vertices.resize(model_.vertexCount());
  for (int v = 0; v < model_.vertexCount(); ++v) bodyMesh_.vertices[v] = ws_.vertex(v).cast<float>();
  bodyMesh_.faces = model_.faces;
  computeVertexNormals(bodyMesh_);
}

void GroundTruthCloth::start(const BodyPose& first) {
  poseBody(first);
  collider_ = std::make_unique<BodyCollider>(model_.faces, bodyMesh_.vertices, options_.collision,
                                               bodyCollisionParts(model_));
  for (int v : waistband_) solver_->pin(v);  // fixed where dressAndSettle puts them
  dressAndSettle(*solver_, *collider_, bodyMesh_, skinGarment(binding_, ws_), options_.dressing);
}

void GroundTruthCloth::advance(const BodyPose& pose) {
  if (!collider_) throw std::logic_error("GroundTruthCloth::advance before start");
  poseBody(pose);
  if (!waistband_.empty()) {
    // The waistband moves kinematically to the skinned garment over the frame, pushed
    // out of the body like the dressing (the skinned waist can dip into a bending body).
    std::vector<Vec3f> skinned = skinGarment(binding_, ws_);
    std::vector<Vec3f> band;
    for (int v : waistband_) band.push_back(skinned[v]);
    resolveBodyPenetration(bodyMesh_, options_.dressing.clearance, band);
    for (std::size_t k = 0; k < waistband_.size(); ++k) solver_->pinTo(waistband_[k], band[k]);
  }
  collider_->setBodyPositions(bodyMesh_.vertices);
  solver_->advanceFrame(*collider_);
  std::vector<Vec3f> x = solver_->positions();
  const std::vector<int> moved =
      resolveBodyPenetration(bodyMesh_, options_.collision.thickness, x, /*insideOnly=*/true);
  for (int v : moved) {
    solver_->setPosition(v, x[v]);
    solver_->setVelocity(v, Vec3f::Zero());
  }
  pushed_ = static_cast<int>(moved.size());
}

TriMesh GroundTruthCloth::upper() const { return slice(solver_->positions(), upperRest_, 0); }

TriMesh GroundTruthCloth::lower() const {
  return slice(solver_->positions(), lowerRest_, static_cast<int>(upperRest_.vertices.size()));
}

std::vector<float> GroundTruthCloth::saveState() const {
  const ClothState& s = solver_->state();
  std::vector<float> out(8 * s.x.size());
  std::memcpy(out.data(), s.x.data(), 16 * s.x.size());
  std::memcpy(out.data() + 4 * s.x.size(), s.v.data(), 16 * s.v.size());
  return out;
}

void GroundTruthCloth::restoreState(const std::vector<float>& state, const BodyPose& pose) {
  ClothState& s = solver_->state();
  if (state.size() != 8 * s.x.size()) {
    throw std::invalid_argument("cloth checkpoint of " + std::to_string(state.size() / 8) +
                                " vertices for " + std::to_string(s.x.size()));
  }
  const std::size_t n = s.x.size();
  for (std::size_t i = 0; i < n; ++i) {
    s.x[i] = Eigen::Map<const Vec4f>(state.data() + 4 * i);
    s.v[i] = Eigen::Map<const Vec4f>(state.data() + 4 * (n + i));
  }
  poseBody(pose);
  collider_ = std::make_unique<BodyCollider>(model_.faces, bodyMesh_.vertices, options_.collision,
                                               bodyCollisionParts(model_));
  for (int v : waistband_) solver_->pin(v);  // as after any frame: fixed, velocity 0
}

}  // namespace simulcap
