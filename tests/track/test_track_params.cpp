// The config sections of the scene and tracker kernels: the defaults file and the structs'
// defaults agree (so a kernel run without a config behaves as the stages do), and a bad
// value is refused naming its key.
#include <gtest/gtest.h>

#include "base/Error.h"
#include "config/Config.h"
#include "scene/FloorDetection.h"
#include "scene/PersonMask.h"
#include "track/TrackingLoop.h"

namespace simulcap {
namespace {

Config defaults() { return Config::loadDefaults(Config::defaultDirectory() / "default.jsonc"); }

TEST(TrackConfig, DefaultsFileMatchesTheStructDefaults) {
  const Config c = defaults();
  const BodyTrackParams t = BodyTrackParams::fromConfig(c), d;
  EXPECT_EQ(t.icpIterations, d.icpIterations);
  EXPECT_EQ(t.lambdaData, d.lambdaData);
  EXPECT_EQ(t.lambdaPrior, d.lambdaPrior);
  EXPECT_EQ(t.lambdaBehind, d.lambdaBehind);
  EXPECT_EQ(t.behindSigmaM, d.behindSigmaM);
  EXPECT_EQ(t.behindMarginM, d.behindMarginM);
  EXPECT_EQ(t.behindSearchPx, d.behindSearchPx);
  EXPECT_EQ(t.dataMaxDistanceM, d.dataMaxDistanceM);
  EXPECT_EQ(t.coarseMaxDistanceM, d.coarseMaxDistanceM);
  EXPECT_EQ(t.dataMinNormalCos, d.dataMinNormalCos);
  EXPECT_EQ(t.robustScaleM, d.robustScaleM);
  EXPECT_EQ(t.depthToModelStep, d.depthToModelStep);
  EXPECT_EQ(t.visibilityToleranceM, d.visibilityToleranceM);
  EXPECT_EQ(t.damping, d.damping);
  EXPECT_EQ(t.freezeHands, d.freezeHands);
  EXPECT_EQ(t.behindMaxM, d.behindMaxM);
  EXPECT_EQ(t.dataOccludedM, d.dataOccludedM);
  EXPECT_EQ(t.explainedM, d.explainedM);
  EXPECT_EQ(t.minObservedPairs, d.minObservedPairs);
  EXPECT_EQ(t.lambdaShape, d.lambdaShape);
  EXPECT_EQ(t.shapeIterations, d.shapeIterations);
  EXPECT_EQ(t.shapeStepSd, d.shapeStepSd);
  EXPECT_EQ(t.shapeLimitSd, d.shapeLimitSd);
  const TrackFailureParams f = TrackFailureParams::fromConfig(c), fd;
  EXPECT_EQ(f.dataRatio, fd.dataRatio);
  EXPECT_EQ(f.behindShare, fd.behindShare);
  EXPECT_EQ(f.priorEnergy, fd.priorEnergy);
  EXPECT_EQ(f.history, fd.history);
  EXPECT_EQ(f.recoveryRounds, fd.recoveryRounds);
  EXPECT_EQ(f.velocity, fd.velocity);
  EXPECT_EQ(f.explainedShare, fd.explainedShare);
  EXPECT_EQ(f.explainedDrop, fd.explainedDrop);
  EXPECT_EQ(f.searchYawsDeg, fd.searchYawsDeg);
  EXPECT_EQ(f.searchAlways, fd.searchAlways);
  EXPECT_EQ(f.maxTurnDegPerFrame, fd.maxTurnDegPerFrame);
  EXPECT_EQ(f.maxTurnDeg, fd.maxTurnDeg);
  EXPECT_EQ(f.holdWhenLost, fd.holdWhenLost);
  // The paper's schedule (Sec. 5): lambda_inter 1.0 for 3 iterations, 10.0 after.
  EXPECT_EQ(t.lambdaBehindAt(0), 1.0);
  EXPECT_EQ(t.lambdaBehindAt(3), 10.0);
  EXPECT_EQ(t.lambdaBehindAt(9), 10.0);
}

TEST(SceneConfig, DefaultsFileMatchesTheStructDefaults) {
  const Config c = defaults();
  const FloorParams f = FloorParams::fromConfig(c), fd;
  EXPECT_EQ(f.minDepthM, fd.minDepthM);
  EXPECT_EQ(f.maxDepthM, fd.maxDepthM);
  EXPECT_EQ(f.maxTiltDeg, fd.maxTiltDeg);
  EXPECT_EQ(f.sampleStepPx, fd.sampleStepPx);
  EXPECT_EQ(f.iterations, fd.iterations);
  EXPECT_EQ(f.inlierM, fd.inlierM);
  EXPECT_EQ(f.refineInlierM, fd.refineInlierM);
  EXPECT_EQ(f.refineIterations, fd.refineIterations);
  EXPECT_EQ(f.minInliers, fd.minInliers);
  EXPECT_EQ(f.seed, fd.seed);
  const PersonMaskParams p = PersonMaskParams::fromConfig(c), pd;
  EXPECT_EQ(p.floorClearanceM, pd.floorClearanceM);
  EXPECT_EQ(p.depthJumpM, pd.depthJumpM);
  EXPECT_EQ(p.attachGapM, pd.attachGapM);
  EXPECT_EQ(p.attachRadiusPx, pd.attachRadiusPx);
  EXPECT_EQ(p.minPartPx, pd.minPartPx);
  EXPECT_EQ(p.minPixels, pd.minPixels);
  EXPECT_EQ(p.fillHolesPx, pd.fillHolesPx);
  EXPECT_EQ(p.rimPx, pd.rimPx);
}

TEST(TrackConfig, BadValuesNameTheirKey) {
  auto refused = [](const std::string& assignment, const std::string& key) {
    Config c = defaults();
    c.set(assignment);
    try {
      BodyTrackParams::fromConfig(c);
      TrackFailureParams::fromConfig(c);
      FloorParams::fromConfig(c);
      PersonMaskParams::fromConfig(c);
      ADD_FAILURE() << "accepted " << assignment;
    } catch (const UsageError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  refused("track.icp_iterations=0", "track.icp_iterations");
  refused("track.lambda_behind=[]", "track.lambda_behind");
  refused("track.data_min_normal_cos=1.5", "track.data_min_normal_cos");
  refused("track.prediction_velocity=2.0", "track.prediction_velocity");
  refused("track.behind_max_m=0.001", "track.behind_max_m");
  refused("track.data_occluded_m=0", "track.data_occluded_m");
  refused("track.min_observed_pairs=-1", "track.min_observed_pairs");
  refused("track.failure_explained_share=1.5", "track.failure_explained_share");
  refused("floor.max_tilt_deg=95.0", "floor.max_tilt_deg");
  refused("person.rim_px=-1", "person.rim_px");
}

}  // namespace
}  // namespace simulcap
