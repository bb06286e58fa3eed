// Speed of one frame's update of the canonical TSDF and parsing volume (libcore/volume/
// CanonicalTsdf.h): the band (5 mm voxels, 6 cm outside and 2 cm inside) around the default
// body in the A-pose 2.5 m in front of a 640x480 camera, its own clean depth, labels and
// colour, every voxel warped by the blend of its joints' transforms. The goal (issue 15):
// at least 30 frames per second on 2 cores. BM_FuseFrame_Deformation: the non-rigid
// refinement of the same frame (EmbeddedDeformation.h: the fit of the node translations to
// the depth from the fused surface's points, then every voxel's displacement) before it.

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "RenderedBody.h"
#include "body/BodyMesh.h"
#include "body/DefaultBody.h"
#include "camera/DepthFilter.h"
#include "camera/PointCloud.h"
#include "volume/CanonicalTsdf.h"
#include "volume/EmbeddedDeformation.h"

namespace {

using namespace simulcap;

struct Scene {
  BodyModel model = makeDefaultBody();
  TriMesh body;
  std::vector<PointSkin> skin;
  cv::Mat depth, labels, color;
  std::vector<Eigen::Matrix<double, 3, 4>> warps{24};

  Scene() {
    const Eigen::Matrix4d T = test::frontCamera();
    body = transformMesh(posedBodyMesh(model, aPose(45.0), Eigen::VectorXd()), T.cast<float>());
    for (int i = 0; i < model.vertexCount(); ++i) {
      PointSkin s;
      for (int k = 0; k < 4; ++k) {
        s.joints[k] = static_cast<std::uint8_t>(model.skinJoints[i][k]);
        s.weights[k] = model.skinWeights[i][k];
      }
      skin.push_back(s);
    }
    depth = test::renderBodyDepth(model, aPose(45.0), Eigen::VectorXd(), T, false);
    labels = cv::Mat(depth.size(), CV_8UC1, cv::Scalar(0));
    labels.setTo(1, depth > 0);
    color = cv::Mat(depth.size(), CV_8UC3, cv::Scalar(40, 40, 200));
    for (auto& m : warps) m << 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0;
  }
};

void BM_FuseFrame_DefaultBody(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  const Scene scene;
  CanonicalTsdf tsdf(scene.body, scene.skin, CanonicalTsdfParams{});
  for (auto _ : state) {
    benchmark::DoNotOptimize(tsdf.integrate(scene.warps, scene.depth, test::kinectCamera(), cv::Mat(), scene.labels, scene.color).updated);
  }
  state.counters["voxels"] = tsdf.voxelCount();
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FuseFrame_DefaultBody)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FuseFrame_Deformation(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  const Scene scene;
  CanonicalTsdf tsdf(scene.body, scene.skin, CanonicalTsdfParams{});
  tsdf.integrate(scene.warps, scene.depth, test::kinectCamera(), cv::Mat(), scene.labels, scene.color);
  const EmbeddedDeformation start(scene.body, scene.skin, EmbeddedDeformationParams{});
  const std::vector<NodeBinding> voxelBindings = start.bind(tsdf.centres(), tsdf.skins());
  const DepthParams dp;
  const cv::Mat filtered = bilateralFilterDepth(scene.depth, dp);
  const cv::Mat depthNormals = normalMap(filtered, test::kinectCamera(), dp);
  DeformationFitStats fit;
  for (auto _ : state) {
    EmbeddedDeformation deform = start;
    fit = deform.fitToSurface(tsdf, voxelBindings, scene.warps, filtered, depthNormals, test::kinectCamera());
    benchmark::DoNotOptimize(deform.displacements(voxelBindings).data());
  }
  state.counters["nodes"] = start.nodeCount();
  state.counters["surface_points"] = fit.points;
  state.counters["pairs"] = fit.pairs;
}
BENCHMARK(BM_FuseFrame_Deformation)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
