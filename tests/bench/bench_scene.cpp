// Speed of the scene kernels on a 640x480 frame with exact depth (tests/support/
// RayCastScene.h: floor, wall, a standing person-sized cylinder and a half-hidden arm):
// the floor's RANSAC plus refinement, and the person mask, both single-threaded code.

#include <benchmark/benchmark.h>

#include "RayCastScene.h"
#include "scene/FloorDetection.h"
#include "scene/PersonMask.h"

namespace {

using namespace simulcap;

void BM_DetectFloor(benchmark::State& state) {
  const test::Scene scene;
  const FloorParams params;
  for (auto _ : state) benchmark::DoNotOptimize(detectFloor(scene.depth, scene.camera, params).inliers);
}
BENCHMARK(BM_DetectFloor)->Unit(benchmark::kMillisecond);

void BM_PersonMask(benchmark::State& state) {
  const test::Scene scene;
  const FloorPlane floor = scene.trueFloor();
  const PersonMaskParams params;
  for (auto _ : state) {
    benchmark::DoNotOptimize(personMask(scene.depth, scene.camera, floor, params).componentPx);
  }
}
BENCHMARK(BM_PersonMask)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
