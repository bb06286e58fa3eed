// Speed of the tracker's per-frame kernel (BodyTracker::track: 6 ICP iterations plus the
// final evaluation) on the default body rendered into 640x480 depth 2.5 m from the camera,
// started 5 degrees per joint off. Issue 13's goal: at most 8 ms per frame on 2 cores.
// --benchmark_filter=TrackFrame; the argument is the thread count. Measured: 45.0 ms on 1
// thread, 34.4 ms on 2 (libcore/track/README.md "Speed, second pass").

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <filesystem>

#include "RenderedBody.h"
#include "body/DefaultBody.h"
#include "body/Kinematics.h"
#include "track/BodyTracker.h"

namespace {

using namespace simulcap;

void BM_TrackFrame(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(0)));
  const BodyModel model = makeDefaultBody();
  const PosePrior prior = PosePrior::read(std::filesystem::path(SIMULCAP_SOURCE_DIR) /
                                          "datasets/body/pose_prior.json");
  const Eigen::Matrix4d T = test::frontCamera();
  const BodyPose truth = aPose(45.0);
  const cv::Mat depth = test::renderBodyDepth(model, truth, Eigen::VectorXd(), T, true, 3);
  const DepthObservation obs = makeDepthObservation(depth, cv::Mat(), test::kinectCamera(), T, DepthParams{});
  BodyTrackParams params;
  BodyTracker tracker(model, Eigen::VectorXd(), &prior, params, test::kinectCamera());
  BodyPose start = truth;
  for (int k = 0; k < 22; ++k) start.rotations[k] += Eigen::Vector3d(0.05, -0.04, 0.06);
  for (auto _ : state) benchmark::DoNotOptimize(tracker.track(obs, start).energies.data);
  state.counters["vertices"] = static_cast<double>(model.templateVertices.size());
}
BENCHMARK(BM_TrackFrame)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
