// Speed of the camera and render kernels on a 640x480 Kinect-like frame
// (fx = fy = 525, cx = 319.5, cy = 239.5). The rasterizer target is <= ~2 ms per
// 20k-triangle render on one core; run with --benchmark_filter=Rasterize.

#include "camera/DepthFilter.h"
#include "camera/PointCloud.h"
#include "mesh/TriMesh.h"
#include "render/Rasterizer.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <opencv2/core.hpp>

namespace {

using namespace simulcap;

PinholeCamera kinect() {
  PinholeCamera cam;
  cam.width = 640, cam.height = 480, cam.fx = cam.fy = 525.0, cam.cx = 319.5, cam.cy = 239.5;
  return cam;
}

/// 2 * 100 * (101 - 1) = 20000 triangles, radius 0.8 m at 2 m: a disc of ~460 px diameter.
TriMesh sphere20k() { return makeUvSphere(Vec3f(0, 0, 2.0f), 0.8f, 101, 100); }

void rasterize(benchmark::State& state, bool cull) {
  const TriMesh mesh = sphere20k();
  RasterOptions options;
  options.cull_back_faces = cull;
  Rasterizer rasterizer(kinect(), options);
  for (auto _ : state) {
    benchmark::DoNotOptimize(rasterizer.render(mesh).depth.data());
    benchmark::ClobberMemory();
  }
  state.counters["triangles"] = static_cast<double>(mesh.faceCount());
}

void BM_Rasterize20k(benchmark::State& state) { rasterize(state, false); }
void BM_Rasterize20kCulled(benchmark::State& state) { rasterize(state, true); }

/// The sphere's depth with +-2 mm of uniform noise, as a sensor-like 640x480 frame.
cv::Mat noisyDepth() {
  Rasterizer rasterizer(kinect());
  cv::Mat depth = rasterizer.render(sphere20k()).depthMat();
  cv::Mat noise(depth.size(), CV_32FC1);
  cv::RNG rng(7);
  rng.fill(noise, cv::RNG::UNIFORM, -0.002, 0.002);
  cv::add(depth, noise, depth, depth > 0);
  return depth;
}

void BM_BilateralFilterDepth(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(0)));
  const cv::Mat depth = noisyDepth();
  cv::Mat out;
  const DepthParams params;
  for (auto _ : state) {
    bilateralFilterDepth(depth, out, params);
    benchmark::DoNotOptimize(out.data);
  }
}

void BM_DepthToPointCloud(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(0)));
  const cv::Mat depth = noisyDepth();
  PointCloud cloud;
  const DepthParams params;
  for (auto _ : state) {
    depthToPointCloud(depth, kinect(), params, cloud);
    benchmark::DoNotOptimize(cloud.points.data());
  }
  state.counters["points"] = static_cast<double>(cloud.size());
}

}  // namespace

BENCHMARK(BM_Rasterize20k)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Rasterize20kCulled)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BilateralFilterDepth)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DepthToPointCloud)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
