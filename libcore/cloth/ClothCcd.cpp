#include "cloth/ClothCcd.h"

#include "base/Error.h"
#include "config/Config.h"

#include <chrono>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cloth/ClothSolver.h"

namespace simulcap {

ClothCcdParams ClothCcdParams::fromConfig(const Config& c) {
  ClothCcdParams p;
  p.eta = c.get<float>("cloth.ccd.eta_m");
  p.hysteresis = c.get<float>("cloth.ccd.hysteresis");
  p.maxPasses = c.get<int>("cloth.ccd.max_passes");
  p.reach = c.get<float>("cloth.ccd.reach_m");
  p.maxReach = c.get<float>("cloth.ccd.max_reach_m");
  p.localBudget = c.get<float>("cloth.ccd.local_budget_m");
  p.framesPerSearch = c.get<int>("cloth.ccd.frames_per_search");
  p.selfCollision = c.get<bool>("cloth.ccd.self_collision");
  p.selfRings = c.get<int>("cloth.ccd.self_rings");
  p.layerOrder = c.get<bool>("cloth.ccd.layer_order");
  p.layerOrderMinCos = c.get<float>("cloth.ccd.layer_order_min_cos");
  p.lowerLayerWeight = c.get<float>("cloth.ccd.lower_layer_weight");
  auto bad = [](const char* key, const std::string& what) {
    throw UsageError(std::string("config: cloth.ccd.") + key + " must be " + what);
  };
  if (!(p.eta > 0.0f)) bad("eta_m", "> 0");
  if (!(p.hysteresis >= 1.0f)) bad("hysteresis", ">= 1");
  if (p.maxPasses < 1) bad("max_passes", ">= 1");
  if (!(p.reach > 0.0f)) bad("reach_m", "> 0");
  if (!(p.maxReach >= p.reach)) bad("max_reach_m", ">= reach_m");
  if (!(p.localBudget >= 0.0f)) bad("local_budget_m", ">= 0");
  if (p.framesPerSearch < 1) bad("frames_per_search", ">= 1");
  if (p.selfRings < 1) bad("self_rings", ">= 1");
  if (!(p.layerOrderMinCos >= -1.0f && p.layerOrderMinCos <= 1.0f)) bad("layer_order_min_cos", "in [-1, 1]");
  if (!(p.lowerLayerWeight >= 0.0f && p.lowerLayerWeight <= 1.0f)) bad("lower_layer_weight", "in [0, 1]");
  return p;
}

namespace {

/// Searches a step may start because a correction moved a vertex out of its reach (each
/// followed by a pass over every pair); beyond, the pass goes on with the cache as it is.
constexpr int kMaxCorrectionSearches = 2;

/// @p params, checked (std::invalid_argument), for @p n vertices with @p layers ids.
ClothCcdParams checkedParams(const ClothCcdParams& params, int n, std::size_t layers) {
  if (static_cast<int>(layers) != n) {
    throw std::invalid_argument("ClothLayerCollider: " + std::to_string(layers) +
                                " layer ids for " + std::to_string(n) + " vertices");
  }
  if (!(params.eta > 0.0f) || !(params.reach > 0.0f) || !(params.maxReach >= params.reach) ||
      !(params.localBudget >= 0.0f) || params.maxPasses < 1 || params.framesPerSearch < 1 ||
      !(params.lowerLayerWeight >= 0.0f && params.lowerLayerWeight <= 1.0f) ||
      params.selfRings < 1 || !(params.hysteresis >= 1.0f)) {
    throw std::invalid_argument(
        "ClothLayerCollider: eta, reach > 0, maxReach >= reach, localBudget >= 0, "
        "maxPasses, framesPerSearch, selfRings >= 1, hysteresis >= 1, lowerLayerWeight in "
        "[0, 1]");
  }
  return params;
}

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

ClothLayerCollider::ClothLayerCollider(const ClothSolver& s, ClothCcdParams params)
    : ClothLayerCollider(s, componentLayers(s.model()), params) {}

ClothLayerCollider::ClothLayerCollider(const ClothSolver& s, std::vector<int> layerOfVertex,
                                       ClothCcdParams params)
    : params_(checkedParams(params, s.vertexCount(), layerOfVertex.size())),
      cache_(ClothLayerTopology(s.model().faces(), std::move(layerOfVertex),
                                params_.selfCollision ? params_.selfRings : 0),
             params_),
      response_(params_, s.vertexCount()) {
  response_.refreshMasses(s);
}

void ClothLayerCollider::beginFrame(ClothSolver& s) {
  frame_ = ClothCcdStats{};
  response_.refreshMasses(s);
  // The cache stays valid across frames (every step checks it); a full search refreshes
  // it every framesPerSearch frames, or when the positions were changed outside the steps.
  const std::vector<Vec4f>& X = s.state().x;
  bool fresh = searches_ > 0 && ++framesSinceSearch_ < params_.framesPerSearch &&
               X.size() == lastX_.size();
  if (fresh) {
    for (std::size_t v = 0; v < X.size() && fresh; ++v) fresh = X[v] == lastX_[v];
  }
  if (fresh) return;
  cache_.searchAtFrameStart(X, frame_);
  ++searches_;
  framesSinceSearch_ = 0;
}

void ClothLayerCollider::endFrame(ClothSolver& s) {
  // Where the frame ended: a later beginFrame sees whether the positions were changed.
  lastX_ = s.state().x;
}

void ClothLayerCollider::searchAtStepStart(ClothSolver& s, const Vec4f& u1) {
  response_.refreshMasses(s);
  cache_.searchAtStepStart(s.previousPositions(), s.state().x, u1, frame_);
  ++searches_;
  framesSinceSearch_ = 0;
}

void ClothLayerCollider::afterStep(ClothSolver& s, int) {
  const std::vector<Vec4f>& X0 = s.previousPositions();
  std::vector<Vec4f>& X1 = s.state().x;
  response_.beginStep(X0, X1);
  const auto tc0 = std::chrono::steady_clock::now();
  const bool inReach = cache_.checkReach(X0, X1);
  frame_.checkSeconds += secondsSince(tc0);
  const Vec4f stepMotion = cache_.meanStepMotion();  // the next step's prediction
  if (!inReach && !cache_.localSearch(X0, X1, frame_)) searchAtStepStart(s, stepMotion);
  const auto tn0 = std::chrono::steady_clock::now();
  int researches = 0;
  int hitsLast = 0;
  for (int pass = 0; pass < params_.maxPasses; ++pass) {
    hitsLast = response_.pass(s, cache_, frame_, pass > 0);
    if (response_.leftReach() && researches < kMaxCorrectionSearches) {
      // A correction left a vertex's reach: search again and test everything anew.
      ++researches;
      ++frame_.correctionSearches;
      response_.clearLeftReach();
      if (!cache_.localSearch(X0, X1, frame_)) searchAtStepStart(s, cache_.translationChange());
      hitsLast = response_.pass(s, cache_, frame_, false);
    }
    if (hitsLast == 0) break;
  }
  frame_.narrowSeconds += secondsSince(tn0);
  if (hitsLast > 0) {
    ++unresolvedSteps_;
    ++frame_.unresolvedSteps;
  }
  cache_.endStep(stepMotion);
}

}  // namespace simulcap
