// The cloth benchmark: a T-shirt plus trousers (~4.6k vertices at 2 cm edges, made
// from the default body's part labels) simulated on the default body walking through CMU
// clip 02_01 (retargeted at 30 fps), with body-cloth collision (cached contact planes on
// the linearly interpolated body). One iteration = one 30 fps frame = 100 steps of the
// paper's dt = 0.33 ms, material "middle" (the default). Body poses are precomputed: the
// iteration measures the simulator only. Cloth-cloth CCD between the garments is measured
// separately, in bench_cloth_ccd.cpp (the same scene with ClothLayerCollider added).
//
// Target: <= 7 ms per frame on 2 CPU cores (the paper: 14 ms on a TITAN Xp).
// Start (GarmentDressing.h, not timed): the rest-pose garments are skinned to the walk's
// first pose, pushed out of the body and settled for 30 frames on the still body.
// Run with --benchmark_filter=ClothFrame.

#include <benchmark/benchmark.h>

#include "GarmentWalkScene.h"
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "body/DefaultBody.h"
#include "body/Retarget.h"
#include "body/Skinning.h"
#include "cloth/BodyCollision.h"
#include "cloth/ClothParams.h"
#include "cloth/ClothSolver.h"
#include "garment/Garment.h"
#include "garment/GarmentDressing.h"

namespace {

using namespace simulcap;

using Scene = bench::GarmentWalkScene;

/// Both benchmarks: 1 and 2 threads, the walk there and back, ms of wall time per frame.
void walkFrames(benchmark::internal::Benchmark* b) {
  b->Arg(1)
      ->Arg(2)
      ->ArgName("threads")
      ->Iterations(bench::kWalkFramesThereAndBack)
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime();
}
using Clock = std::chrono::steady_clock;

/// Splits a frame's time into the body collider's beginFrame (grid, walks, discovery) and
/// the steps: hooks placed before and after the collider in a ClothHookPair.
struct FrameSplit {
  struct Before {
    Clock::time_point start;
    void beginFrame(ClothSolver&) { start = Clock::now(); }
    void beforeStep(ClothSolver&, int) {}
    void afterStep(ClothSolver&, int) {}
    void endFrame(ClothSolver&) {}
  };
  struct After {
    const Before* before = nullptr;
    Clock::time_point stepsStart;
    double beginSeconds = 0.0, stepSeconds = 0.0;
    void beginFrame(ClothSolver&) {
      stepsStart = Clock::now();
      beginSeconds += std::chrono::duration<double>(stepsStart - before->start).count();
    }
    void beforeStep(ClothSolver&, int) {}
    void afterStep(ClothSolver&, int) {}
    void endFrame(ClothSolver&) {
      stepSeconds += std::chrono::duration<double>(Clock::now() - stepsStart).count();
    }
  };
  Before before;
  After after;
  FrameSplit() { after.before = &before; }
};
const Scene& scene() { return bench::garmentWalkScene(); }

void BM_ClothFrame_TShirtTrousers_DefaultBodyWalk(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(0)));
  const Scene& sc = scene();
  bench::DressedWalk walk = bench::dressedWalk(sc);
  ClothSolver& solver = walk.solver;
  BodyCollider& collider = walk.collider;
  const ClothParams& params = solver.params();
  // A simulation that blew up would time nothing useful.
  const double kinetic = solver.energy().kinetic;
  if (!(kinetic < 1.0)) {
    state.SkipWithError(("cloth not at rest after dressing: kinetic energy " +
                         std::to_string(kinetic) + " J").c_str());
    return;
  }
  const int n = static_cast<int>(sc.bodyFrames.size());
  FrameSplit split;
  int frame = 0, direction = 1;  // walk forward, then back (no jump at the end)
  for (auto _ : state) {
    if (frame + direction < 0 || frame + direction >= n) direction = -direction;
    frame += direction;
    collider.setBodyPositions(sc.bodyFrames[frame]);
    ClothHookPair<FrameSplit::Before, BodyCollider> timed{split.before, collider};
    ClothHookPair<decltype(timed), FrameSplit::After> hooks{timed, split.after};
    solver.advanceFrame(hooks);
    benchmark::DoNotOptimize(solver.state().x.data());
  }
  // Per frame: the collider's beginFrame and the 100 steps (springs, integration and the
  // per-step collision together), in ms.
  state.counters["begin_frame_ms"] = 1e3 * split.after.beginSeconds / state.iterations();
  state.counters["steps_ms"] = 1e3 * split.after.stepSeconds / state.iterations();
  const double steps = static_cast<double>(state.iterations()) * params.stepsPerFrame;
  state.counters["springs_per_s"] =
      benchmark::Counter(steps * solver.springsPerStep(), benchmark::Counter::kIsRate);
  state.counters["cloth_vertices"] = solver.vertexCount();
  state.counters["contacts"] = static_cast<double>(collider.contactCount());
  state.counters["researches_per_frame"] = static_cast<double>(collider.researchesLastFrame());
  state.counters["rewalks_per_frame"] = static_cast<double>(collider.rewalksLastFrame());
  state.counters["kinetic_J"] = solver.energy().kinetic;
}
BENCHMARK(BM_ClothFrame_TShirtTrousers_DefaultBodyWalk)->Apply(walkFrames);

/// The floor under the figure above: the same dressed garments and steps with no hook at
/// all (springs, hinges and the integration only; the cloth falls freely, which costs the
/// kernels the same). The body collision's share is the difference of the two.
void BM_ClothFrame_TShirtTrousers_NoCollision(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(0)));
  bench::DressedWalk walk = bench::dressedWalk(scene());
  ClothSolver& solver = walk.solver;
  for (auto _ : state) {
    solver.advanceFrame();
    benchmark::DoNotOptimize(solver.state().x.data());
  }
  const double steps = static_cast<double>(state.iterations()) * solver.params().stepsPerFrame;
  state.counters["springs_per_s"] =
      benchmark::Counter(steps * solver.springsPerStep(), benchmark::Counter::kIsRate);
  state.counters["cloth_vertices"] = solver.vertexCount();
}
BENCHMARK(BM_ClothFrame_TShirtTrousers_NoCollision)->Apply(walkFrames);

}  // namespace
BENCHMARK_MAIN();
