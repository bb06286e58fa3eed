// Speed of the cloth simulator core (libcore/cloth) alone, WITHOUT collisions: the
// springs, hinges and integration. The full case (T-shirt + trousers on the moving
// default body, with body collision) is bench_cloth_garments.cpp.
//
// One iteration = one 30 fps frame = 100 steps of dt = 0.33 ms (the paper's constants,
// material "hard") on a 1.4 m x 1.4 m sheet at 2 cm edges: 71 x 71 = 5041 vertices,
// 14,840 stretching springs, 14,560 torsion springs, hanging from its pinned top row.
// The target for the full simulator (collisions included) is <= 7 ms per frame on 2 cores;
// the paper reports 14 ms on a TITAN Xp. Run with --benchmark_filter=ClothFrame.

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cmath>

#include "cloth/BodyCollision.h"
#include "cloth/ClothKernels.h"
#include "cloth/ClothShapes.h"
#include "cloth/ClothSolver.h"

namespace {

using namespace simulcap;

ClothParams hardParams() { return ClothParams::forMaterial("hard"); }

/// The sheet in the vertical plane y = 0, top row at z = 1.4 m, pinned; it starts with a
/// slight sway so the hinges are not all at rest.
ClothSolver hangingSheet(const ClothParams& params = hardParams()) {
  const int n = 70;
  const float h = 0.02f;
  const TriMesh mesh = makeClothGrid(n, n, h, Vec3f(0, 0, 0), Vec3f::UnitX(), Vec3f::UnitZ());
  ClothSolver solver(ClothModel::fromMesh(mesh, params.arealDensity(), "sheet"), params);
  for (int i = 0; i <= n; ++i) solver.pin(n * (n + 1) + i);
  for (int v = 0; v < solver.vertexCount(); ++v) {
    const Vec3f p = solver.position(v);
    solver.setVelocity(v, Vec3f(0, 0.2f * std::sin(7.0f * p.x()) * (1.4f - p.z()), 0));
  }
  return solver;
}

void BM_ClothFrame_NoCollision_Sheet5k(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(0)));
  ClothSolver solver = hangingSheet();
  solver.advanceFrame();  // warm up
  for (auto _ : state) {
    solver.advanceFrame();
    benchmark::DoNotOptimize(solver.state().x.data());
    benchmark::ClobberMemory();
  }
  const double steps = static_cast<double>(state.iterations()) * solver.params().stepsPerFrame;
  state.counters["springs_per_s"] =
      benchmark::Counter(steps * solver.springsPerStep(), benchmark::Counter::kIsRate);
  state.counters["stretch_per_s"] = benchmark::Counter(
      steps * solver.model().stretchSprings().size(), benchmark::Counter::kIsRate);
  state.counters["torsion_per_s"] = benchmark::Counter(
      steps * solver.model().torsionSprings().size(), benchmark::Counter::kIsRate);
  state.counters["vertices"] = solver.vertexCount();
  state.counters["stretch_springs"] = solver.model().stretchSprings().size();
  state.counters["torsion_springs"] = solver.model().torsionSprings().size();
}
BENCHMARK(BM_ClothFrame_NoCollision_Sheet5k)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The kernels of one step on their own, one thread, for profiling: 0 the free (boundary)
// stretching springs, 1 the torsion springs with the stretching springs of their edges,
// 2 the vertex pass (gather and integrate).
void BM_ClothKernel(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 1);
  ClothSolver solver = hangingSheet();
  const ClothModel& m = solver.model();
  const ClothIncidence& inc = m.incidence();
  const int kind = static_cast<int>(state.range(0));
  std::vector<Vec4f> forces(inc.entryCount(), Vec4f::Zero());
  std::vector<Vec4f> v(solver.state().v), xOut(solver.vertexCount());
  std::vector<float> mass = m.masses(), zero(solver.vertexCount(), 0.0f),
                     one(solver.vertexCount(), 1.0f);
  const Vec4f* x = solver.state().x.data();
  VertexPassData d{inc.rowBegin.data(),
                   forces.data(),
                   x,
                   v.data(),
                   solver.state().fExt.data(),
                   mass.data(),
                   zero.data(),
                   zero.data(),
                   one.data(),
                   Vec4f::Zero(),
                   0.00033f,
                   xOut.data()};
  const int nFree = static_cast<int>(inc.freeSprings.size());
  for (auto _ : state) {
    if (kind == 0) {
      evalStretchSprings(m.stretchSprings(), inc, x, 1300.0f, 0, nFree, forces.data());
    } else if (kind == 1) {
      evalTorsionSprings(m.torsionSprings(), inc, x, 1300.0f, 0.1f, 1.0f, 0, m.torsionSprings().size(),
                         forces.data());
    } else {
      integrateVertices(d, 0, solver.vertexCount());
    }
    benchmark::ClobberMemory();
  }
  const int items = kind == 0   ? nFree
                    : kind == 1 ? m.torsionSprings().size()
                                : solver.vertexCount();
  state.SetItemsProcessed(state.iterations() * items);
}
BENCHMARK(BM_ClothKernel)->ArgName("kernel")->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);

// The second integrator (XPBD, ClothXpbd.h) on the same hanging sheet: one 1/30 s frame
// as one step of `substeps` substeps, one sweep each (the ground-truth generator uses 100
// substeps x 2 sweeps at 1 cm). Args: threads, substeps per frame.
void BM_XpbdFrame_Sheet5k(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(0)));
  ClothParams p = hardParams();
  p.integrator = ClothIntegrator::kXpbd;
  p.dt = 1.0f / 30.0f;
  p.stepsPerFrame = 1;
  p.xpbdSubsteps = static_cast<int>(state.range(1));
  p.xpbdIterations = 1;
  ClothSolver solver = hangingSheet(p);
  solver.advanceFrame();  // warm up
  for (auto _ : state) {
    solver.advanceFrame();
    benchmark::DoNotOptimize(solver.state().x.data());
    benchmark::ClobberMemory();
  }
  state.counters["substeps_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * p.xpbdSubsteps, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_XpbdFrame_Sheet5k)
    ->ArgNames({"threads", "substeps"})
    ->ArgsProduct({{1, 2}, {10, 20, 40, 100}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Body-cloth collision at the size of a body: a 1.4 m sheet (5,041 vertices at 2 cm)
// dropped over a sphere of 10,080 triangles (r = 0.3 m), material middle, 100 steps per
// frame with the collider's hooks (BodyCollision.h) on a static body. Args: threads.
void BM_ClothFrame_Sheet5kOnSphere10k(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(0)));
  const TriMesh sphere = makeUvSphere(Vec3f::Zero(), 0.3f, 72, 70);
  const ClothParams p;
  ClothSolver solver(ClothModel::fromMesh(makeClothGrid(70, 70, 0.02f, Vec3f(-0.7f, -0.7f, 0.31f)),
                                          p.arealDensity()),
                     p);
  BodyCollider body(sphere.faces, sphere.vertices);
  solver.advanceFrame(body);  // warm up: the first contacts
  for (auto _ : state) {
    solver.advanceFrame(body);
    benchmark::DoNotOptimize(solver.state().x.data());
    benchmark::ClobberMemory();
  }
  state.counters["contacts"] = body.contactCount();
  state.counters["body_faces"] = sphere.faces.size();
}
BENCHMARK(BM_ClothFrame_Sheet5kOnSphere10k)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
