#include "cloth/ClothSolver.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "base/Error.h"
#include "cloth/ClothForces.h"
#include "cloth/ClothKernels.h"
#include "cloth/ClothParallel.h"
#include "cloth/ClothXpbd.h"

namespace simulcap {

namespace {

using cloth_parallel::forParts;
using cloth_parallel::partBegin;

/// Parts per step: one per thread of the current arena, fewer for small cloths (a part
/// below ~256 vertices is not worth a thread).
int partCount(int vertices) {
  const int threads = tbb::this_task_arena::max_concurrency();
  return std::max(1, std::min(threads, vertices / 256));
}

std::string vecText(const Vec4f& p) {
  std::ostringstream os;
  os << "(" << p[0] << ", " << p[1] << ", " << p[2] << ")";
  return os.str();
}

bool finite3(const Vec4f& p) { return p.head<3>().allFinite(); }

}  // namespace

ClothSolver::ClothSolver(ClothModel model, const ClothParams& params)
    : model_(std::move(model)), params_(params) {
  if (std::string problem = params_.validate(); !problem.empty()) {
    throw UsageError("cloth parameters: " + problem);
  }
  const int n = model_.vertexCount();
  state_.x.resize(n);
  for (int i = 0; i < n; ++i) state_.x[i] = toVec4(model_.restPositions()[i]);
  state_.v.assign(n, Vec4f::Zero());
  state_.fExt.assign(n, Vec4f::Zero());
  invMassDt_.resize(n);
  dampForce_.resize(n);
  keep_.resize(n);
  pinned_.assign(n, 0);
  pinTarget_.assign(n, Vec4f::Zero());
  for (int i = 0; i < n; ++i) updateVertexCoefficients(i);
  setGravityDirection(Vec3f(0, 0, -1));
  forces_.assign(model_.incidence().entryCount(), Vec4f::Zero());
  xNext_.assign(n, Vec4f::Zero());
  if (params_.integrator == ClothIntegrator::kXpbd) {
    xpbd_ = std::make_unique<XpbdClothStepper>(model_, params_);
    invMass_ = XpbdClothStepper::inverseMasses(model_, pinned_);
  }
}

ClothSolver::~ClothSolver() = default;

const std::vector<Vec4f>& ClothSolver::previousPositions() const {
  return xpbd_ ? xpbd_->previousPositions() : xNext_;
}
ClothSolver::ClothSolver(ClothSolver&&) noexcept = default;

void ClothSolver::updateVertexCoefficients(int v) {
  const float m = model_.masses()[v];
  const bool free = !pinned_[v];
  invMassDt_[v] = free ? params_.dt / m : 0.0f;
  if (!invMass_.empty()) invMass_[v] = free ? 1.0f / m : 0.0f;
  dampForce_[v] = 0.0f;
  keep_[v] = 1.0f;
  if (!free) return;
  switch (params_.dampingMode) {
    case DampingMode::kForce:
      dampForce_[v] = params_.damping * m / params_.vertexMassKg;
      break;
    case DampingMode::kLinear:
      keep_[v] = 1.0f - params_.damping * params_.dt;
      break;
    case DampingMode::kPerStep:
      keep_[v] = 1.0f - params_.damping;
      break;
  }
}

void ClothSolver::setPosition(int v, const Vec3f& p) { state_.x[v] = toVec4(p); }

void ClothSolver::setVelocity(int v, const Vec3f& vel) {
  if (!pinned_[v]) state_.v[v] = toVec4(vel);
}

std::vector<Vec3f> ClothSolver::positions() const {
  std::vector<Vec3f> p(state_.x.size());
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = toVec3(state_.x[i]);
  return p;
}

void ClothSolver::setPositions(const std::vector<Vec3f>& p) {
  if (p.size() != state_.x.size()) {
    throw std::invalid_argument("ClothSolver::setPositions: " + std::to_string(p.size()) +
                                " positions for " + std::to_string(state_.x.size()) + " vertices");
  }
  for (std::size_t i = 0; i < p.size(); ++i) state_.x[i] = toVec4(p[i]);
}

TriMesh ClothSolver::mesh() const {
  TriMesh m;
  m.vertices = positions();
  m.faces = model_.faces();
  if (!m.faces.empty()) computeVertexNormals(m);
  return m;
}

void ClothSolver::setGravityDirection(const Vec3f& direction) {
  const float len = direction.norm();
  if (!(len > 0.0f) || !std::isfinite(len)) {
    throw std::invalid_argument("ClothSolver::setGravityDirection: zero or non-finite direction");
  }
  gravity_ = toVec4(direction * (params_.gravity / len));
}

void ClothSolver::setExternalForces(const std::vector<Vec3f>& f) {
  if (f.size() != state_.fExt.size()) {
    throw std::invalid_argument("ClothSolver::setExternalForces: size mismatch");
  }
  for (std::size_t i = 0; i < f.size(); ++i) state_.fExt[i] = toVec4(f[i]);
}

void ClothSolver::scaleExternalForces(const std::vector<float>& weights) {
  if (weights.size() != state_.fExt.size()) {
    throw std::invalid_argument("ClothSolver::scaleExternalForces: size mismatch");
  }
  for (std::size_t i = 0; i < weights.size(); ++i) state_.fExt[i] *= weights[i];
}

void ClothSolver::clearExternalForces() {
  std::fill(state_.fExt.begin(), state_.fExt.end(), Vec4f::Zero());
}

void ClothSolver::pin(int v) {
  pinned_[v] = 1;
  state_.v[v] = Vec4f::Zero();
  kinematic_.erase(std::remove(kinematic_.begin(), kinematic_.end(), v), kinematic_.end());
  updateVertexCoefficients(v);
}

void ClothSolver::pinTo(int v, const Vec3f& target) {
  pin(v);
  pinTarget_[v] = toVec4(target);
  kinematic_.push_back(v);
  const float T = params_.dt * static_cast<float>(params_.stepsPerFrame);
  state_.v[v] = (pinTarget_[v] - state_.x[v]) / T;
}

void ClothSolver::unpin(int v) {
  pinned_[v] = 0;
  kinematic_.erase(std::remove(kinematic_.begin(), kinematic_.end(), v), kinematic_.end());
  updateVertexCoefficients(v);
}

void ClothSolver::restoreVelocities(const VelocitySnapshot& snapshot) {
  if (snapshot.v.size() != state_.v.size()) {
    throw std::invalid_argument("ClothSolver::restoreVelocities: snapshot of another cloth");
  }
  state_.v = snapshot.v;
  for (int i = 0; i < vertexCount(); ++i) {
    if (pinned_[i]) state_.v[i] = Vec4f::Zero();
  }
  // Kinematic pins keep their frame velocity.
  const float T = params_.dt * static_cast<float>(params_.stepsPerFrame);
  for (int v : kinematic_) state_.v[v] = (pinTarget_[v] - state_.x[v]) / T;
}

void ClothSolver::beginFrameInternal() {}

void ClothSolver::endFrameInternal() {
  for (int v : kinematic_) {
    state_.x[v] = pinTarget_[v];
    state_.v[v] = Vec4f::Zero();
  }
  kinematic_.clear();
  ++frame_;
}

void ClothSolver::step(VertexRangeFn fn, void* ctx) {
  switch (params_.integrator) {
    case ClothIntegrator::kSymplecticEuler:
      stepSymplecticEuler(fn, ctx);
      break;
    case ClothIntegrator::kXpbd:
      if (!xpbd_->step(state_, params_.dt, invMass_, gravity_)) {
        throwDiverged(xpbd_->previousPositions());
      }
      break;
  }
  ++totalSteps_;
}

void ClothSolver::stepSymplecticEuler(VertexRangeFn fn, void* ctx) {
  const StretchSprings& springs = model_.stretchSprings();
  const TorsionSprings& hinges = model_.torsionSprings();
  const ClothIncidence& inc = model_.incidence();
  const int ns = static_cast<int>(inc.freeSprings.size()), nh = hinges.size(), n = vertexCount();
  const Vec4f* x = state_.x.data();

  const int parts = partCount(n);
  partOk_.assign(parts, 1);  // no allocation after the first step
  const float k = params_.stretchK, w = params_.torsionW;
  const float floorSq = params_.torsionLeverFloor * params_.torsionLeverFloor;
  Vec4f* forces = forces_.data();

  // 1. Element pass: every spring and hinge writes only its own entries.
  forParts(parts, [&](int part) {
    const int s0 = partBegin(ns, part, parts), s1 = partBegin(ns, part + 1, parts);
    if (s1 > s0) evalStretchSprings(springs, inc, x, k, s0, s1, forces);
    const int h0 = partBegin(nh, part, parts), h1 = partBegin(nh, part + 1, parts);
    if (h1 > h0) evalTorsionSprings(hinges, inc, x, k, w, floorSq, h0, h1, forces);
  });

  // 2. Vertex pass: gather, integrate into the second position buffer.
  VertexPassData d;
  d.rowBegin = inc.rowBegin.data();
  d.forces = forces;
  d.x = x;
  d.v = state_.v.data();
  d.fExt = state_.fExt.data();
  d.mass = model_.masses().data();
  d.invMassDt = invMassDt_.data();
  d.dampForce = dampForce_.data();
  d.keep = keep_.data();
  d.gravity = gravity_;
  d.dt = params_.dt;
  d.xOut = xNext_.data();
  char* ok = partOk_.data();
  forParts(parts, [&](int part) {
    const int v0 = partBegin(n, part, parts), v1 = partBegin(n, part + 1, parts);
    ok[part] = integrateVertices(d, v0, v1) ? 1 : 0;
    if (fn && v1 > v0) fn(ctx, v0, v1, d.xOut, d.v);
  });
  state_.x.swap(xNext_);
  if (std::find(partOk_.begin(), partOk_.end(), 0) != partOk_.end()) throwDiverged(xNext_);
}

void ClothSolver::throwDiverged(const std::vector<Vec4f>& xBefore) const {
  const int n = vertexCount();
  std::ostringstream where;
  if (stepInFrame_ >= 0) {
    where << "frame " << frame_ << ", step " << stepInFrame_ << " of " << params_.stepsPerFrame;
  } else {
    where << "step " << totalSteps_ << " (outside a frame)";
  }
  where << ", dt " << params_.dt << " s";
  const long frame = stepInFrame_ >= 0 ? frame_ : -1;
  const long step = stepInFrame_ >= 0 ? stepInFrame_ : totalSteps_;
  // A non-finite input (set from outside) is the cause; name it rather than the first
  // neighbour it spread to.
  for (int i = 0; i < n; ++i) {
    if (!finite3(xBefore[i])) {
      throw ClothDivergedError("cloth state not finite at " + where.str() + ": vertex " +
                                   std::to_string(i) + " entered the step with position " +
                                   vecText(xBefore[i]),
                               frame, step, i);
    }
  }
  for (int i = 0; i < n; ++i) {
    if (!finite3(state_.fExt[i])) {
      throw ClothDivergedError("cloth state not finite at " + where.str() + ": vertex " +
                                   std::to_string(i) + " has external force F_m " +
                                   vecText(state_.fExt[i]),
                               frame, step, i);
    }
  }
  for (int i = 0; i < n; ++i) {
    if (!finite3(state_.x[i]) || !finite3(state_.v[i])) {
      throw ClothDivergedError(
          "cloth simulation diverged at " + where.str() + ": vertex " + std::to_string(i) +
              " has position " + vecText(state_.x[i]) + " and velocity " + vecText(state_.v[i]) +
              " (unstable time step or stiffness for material \"" + params_.material + "\"?)",
          frame, step, i);
    }
  }
  throw ClothDivergedError("cloth state not finite at " + where.str(), frame, step, -1);
}

ClothEnergy ClothSolver::energy() const {
  ClothEnergy e;
  const auto& m = model_.masses();
  const Vec4f* x = state_.x.data();
  for (int i = 0; i < vertexCount(); ++i) {
    e.kinetic += 0.5 * m[i] * state_.v[i].head<3>().cast<double>().squaredNorm();
    e.gravity -= m[i] * gravity_.head<3>().cast<double>().dot(x[i].head<3>().cast<double>());
  }
  const StretchSprings& s = model_.stretchSprings();
  for (int k = 0; k < s.size(); ++k) {
    const double len = (x[s.v1[k]] - x[s.v0[k]]).head<3>().cast<double>().norm();
    e.stretch += stretchEnergy(len, s.restLength[k], params_.stretchK);
  }
  const TorsionSprings& h = model_.torsionSprings();
  for (int k = 0; k < h.size(); ++k) {
    const float a = dihedralAngle(toVec3(x[h.v0[k]]), toVec3(x[h.v1[k]]), toVec3(x[h.v2[k]]),
                                  toVec3(x[h.v3[k]]));
    e.torsion += torsionEnergy(a, h.restAngle[k], params_.torsionW);
  }
  return e;
}

}  // namespace simulcap
