#include "track/TrackParams.h"

#include <algorithm>
#include <cmath>

#include "base/Error.h"
#include "config/Config.h"

namespace simulcap {

BodyTrackParams BodyTrackParams::fromConfig(const Config& c) {
  BodyTrackParams p;
  p.icpIterations = c.get<int>("track.icp_iterations");
  p.lambdaData = c.get<double>("track.lambda_data");
  p.lambdaPrior = c.get<double>("track.lambda_prior");
  p.depthToModelStep = c.get<int>("track.depth_to_model_step");
  p.explainedM = c.get<double>("track.explained_m");
  p.lambdaBehind = c.get<std::vector<double>>("track.lambda_behind");
  p.behindSigmaM = c.get<double>("track.behind_sigma_m");
  p.behindMarginM = c.get<double>("track.behind_margin_m");
  p.behindMaxM = c.get<double>("track.behind_max_m");
  p.behindSearchPx = c.get<int>("track.behind_search_px");
  p.dataMaxDistanceM = c.get<double>("track.data_max_distance_m");
  p.dataOccludedM = c.get<double>("track.data_occluded_m");
  p.coarseMaxDistanceM = c.get<double>("track.coarse_max_distance_m");
  p.dataMinNormalCos = c.get<double>("track.data_min_normal_cos");
  p.robustScaleM = c.get<double>("track.robust_scale_m");
  p.visibilityToleranceM = c.get<double>("track.visibility_tolerance_m");
  p.damping = c.get<double>("track.damping");
  p.minObservedPairs = c.get<int>("track.min_observed_pairs");
  p.freezeHands = c.get<bool>("track.freeze_hands");
  p.lambdaShape = c.get<double>("track.lambda_shape");
  p.shapeIterations = c.get<int>("track.shape_iterations");
  p.shapeStepSd = c.get<double>("track.shape_step_sd");
  p.shapeLimitSd = c.get<double>("track.shape_limit_sd");
  const std::string problem = p.validate();
  if (!problem.empty()) throw UsageError("config: " + problem);
  return p;
}

double BodyTrackParams::lambdaBehindAt(int it) const {
  if (lambdaBehind.empty()) return 0.0;
  return lambdaBehind[std::min<std::size_t>(static_cast<std::size_t>(std::max(it, 0)),
                                            lambdaBehind.size() - 1)];
}


std::string BodyTrackParams::validate() const {
  auto nonNegative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (icpIterations < 1) return "track.icp_iterations must be >= 1";
  if (!nonNegative(lambdaData) || !nonNegative(lambdaPrior)) {
    return "track.lambda_data and track.lambda_prior must be >= 0";
  }
  if (lambdaBehind.empty()) return "track.lambda_behind must list at least one value";
  for (double l : lambdaBehind) {
    if (!nonNegative(l)) return "track.lambda_behind values must be >= 0";
  }
  if (!positive(explainedM)) return "track.explained_m must be > 0";
  if (depthToModelStep < 0) return "track.depth_to_model_step must be >= 0";
  if (!nonNegative(behindSigmaM) || !nonNegative(behindMarginM)) {
    return "track.behind_sigma_m and track.behind_margin_m must be >= 0";
  }
  if (!(behindMaxM > behindMarginM) || !std::isfinite(behindMaxM)) {
    return "track.behind_max_m must be finite and > track.behind_margin_m";
  }
  if (behindSearchPx < 0) return "track.behind_search_px must be >= 0";
  if (!positive(dataMaxDistanceM)) return "track.data_max_distance_m must be > 0";
  if (!positive(dataOccludedM)) return "track.data_occluded_m must be > 0";
  if (!positive(coarseMaxDistanceM)) return "track.coarse_max_distance_m must be > 0";
  if (!(dataMinNormalCos >= -1 && dataMinNormalCos <= 1)) {
    return "track.data_min_normal_cos must lie in [-1, 1]";
  }
  if (!positive(robustScaleM)) return "track.robust_scale_m must be > 0";
  if (!positive(visibilityToleranceM)) return "track.visibility_tolerance_m must be > 0";
  if (minObservedPairs < 0) return "track.min_observed_pairs must be >= 0";
  if (!nonNegative(damping)) return "track.damping must be >= 0";
  if (!nonNegative(lambdaShape)) return "track.lambda_shape must be >= 0";
  if (shapeIterations < 0) return "track.shape_iterations must be >= 0";
  if (!positive(shapeStepSd)) return "track.shape_step_sd must be > 0";
  if (!positive(shapeLimitSd)) return "track.shape_limit_sd must be > 0";
  return "";
}

}  // namespace simulcap
