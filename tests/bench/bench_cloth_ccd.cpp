// The cloth benchmark with cloth-cloth collision: the scene of
// bench_cloth_garments.cpp (T-shirt + trousers, ~4.6k vertices at 2 cm, on the default body
// walking through CMU 02_01 at 30 fps, body collision, material "middle", 100 steps of
// 0.33 ms per frame) plus ClothLayerCollider (ClothCcd.h) between the two garments: the
// trousers are layer 0, the T-shirt layer 1 (outside, layer order on). One iteration = one
// frame. Body poses are precomputed; the start (dressing: skinned to the first pose, pushed
// out of the body, 30 frames settled on the still body, body collision only) is not timed.
//
// Argument self: ClothCcdParams::selfCollision (1, the default: pairs within each garment
// too, e.g. one trouser leg against the other; 0: between the garments only).
//
// Counters: ccd_ms_per_frame (the collider's own hook time, measured inside the frame),
// candidates_per_frame (vertex-triangle + edge-edge pairs cached, mean over the frames;
// self_candidates_per_frame of them within a garment), searches_per_frame (1 = only the
// frame's search), local_searches_per_frame (regrids_per_frame of them rebuilt the grids),
// bound_failed_per_frame (pairs past the distance bound: box and Bernstein tests),
// narrow_per_frame (pairs that reached the cubic), proximity_per_frame (pairs tested for
// proximity only), hits_per_frame (corrections), unresolved_steps (total).
// Run with --benchmark_filter=ClothFrame; compare with bench_cloth_garments back to back.
//
// Measured (2-core AMD EPYC 2.1 GHz, shared machine, 1 / 2 threads, 170 frames; issue 10):
// before self-collision and hysteresis, frame 47 / 36 ms, collider 21 / 19 ms, 2.7k cubics,
// 86k pairs past the distance bound, 399 corrections per frame, 673 steps unresolved;
// with the hysteresis, self 0: frame 44 / 38 ms, collider 17 / 17 ms, 181 cubics + 3.8k
// proximity tests, 41k past the bound, 554 corrections per frame, 1 step unresolved;
// self 1: frame 519 / 512 ms, collider 470 / 475 ms (searches 420 ms: 157 local searches
// per frame, every vertex near and the limbs leaving their reaches relative to the common
// translation), 10k pairs within the garments, 4.4k corrections per frame, 7.6k of the
// 17k steps unresolved (the armpits pinch the sleeve against the side closer than the
// body thickness on both plus eta allow). Two sheets: 207 us per step before (27 cubics,
// 3.4k past the bound, 128 steps unresolved), 179 us with the hysteresis (12 cubics +
// 68 proximity tests, 1.0k past the bound, none unresolved), 199 us at hysteresis 1
// (266 exact tests, 52 corrections per step, 3.3k steps unresolved).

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
#include "cloth/ClothCcd.h"
#include "cloth/ClothParams.h"
#include "cloth/ClothShapes.h"
#include "cloth/ClothSolver.h"
#include "garment/LayerInversions.h"
#include "garment/Garment.h"
#include "garment/GarmentDressing.h"

namespace {

using namespace simulcap;

using Scene = bench::GarmentWalkScene;
const Scene& scene() { return bench::garmentWalkScene(); }

/// Shirt vertices over the trousers (closest trousers point inside a triangle, within
/// 3 cm) and those of them on the inner side of that triangle (brute force, untimed).
std::pair<int, int> shirtOverAndInsideTrousers(const ClothSolver& s, int nShirt) {
  const std::vector<Vec3f> x = s.positions();
  const std::vector<Vec3i>& faces = s.model().faces();
  int over = 0, inside = 0;
  for (int v = 0; v < nShirt; ++v) {
    float best = 0.03f * 0.03f;
    int bt = -1;
    Vec3f bw, bq;
    for (int t = 0; t < static_cast<int>(faces.size()); ++t) {
      const Vec3i& f = faces[t];
      if (f[0] < nShirt) continue;
      Vec3f w;
      const Vec3f q = closestPointOnTriangle(x[v], x[f[0]], x[f[1]], x[f[2]], w);
      const float d = (q - x[v]).squaredNorm();
      if (d < best) best = d, bt = t, bw = w, bq = q;
    }
    if (bt < 0 || bw.minCoeff() < 1e-3f) continue;
    ++over;
    const Vec3i& f = faces[bt];
    if ((x[v] - bq).dot((x[f[1]] - x[f[0]]).cross(x[f[2]] - x[f[0]])) <= 0.0f) ++inside;
  }
  return {over, inside};
}

/// The collider's hook calls, timed.
struct TimedLayers {
  ClothLayerCollider& c;
  double seconds = 0.0;
  void beginFrame(ClothSolver& s) {
    const auto t0 = std::chrono::steady_clock::now();
    c.beginFrame(s);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  void beforeStep(ClothSolver&, int) {}
  void afterStep(ClothSolver& s, int i) {
    const auto t0 = std::chrono::steady_clock::now();
    c.afterStep(s, i);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  void endFrame(ClothSolver& s) { c.endFrame(s); }
};

void BM_ClothFrame_TShirtTrousers_DefaultBodyWalk_WithLayerCcd(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(0)));
  const Scene& sc = scene();
  bench::DressedWalk walk = bench::dressedWalk(sc);
  ClothSolver& solver = walk.solver;
  BodyCollider& collider = walk.collider;
  const ClothParams& params = solver.params();
  const double kinetic = solver.energy().kinetic;
  if (!(kinetic < 1.0)) {
    state.SkipWithError(("cloth not at rest after dressing: kinetic energy " +
                         std::to_string(kinetic) + " J").c_str());
    return;
  }
  // Trousers layer 0, T-shirt layer 1 (outside).
  std::vector<int> layer(solver.vertexCount(), 0);
  std::fill(layer.begin(), layer.begin() + sc.shirtVertices, 1);
  ClothCcdParams ccdParams;
  ccdParams.layerOrder = true;
  ccdParams.selfCollision = state.range(1) != 0;
  ClothLayerCollider layers(solver, layer, ccdParams);
  ClothHookPair<BodyCollider, ClothLayerCollider> hooksSettle{collider, layers};
  // The dressing (body collision only) leaves the garments interpenetrating where they
  // overlap: repair that, then settle 10 more frames with both colliders (untimed).
  const std::pair<int, int> dressed = shirtOverAndInsideTrousers(solver, sc.shirtVertices);
  const int repairs =
      resolveLayerInversions(solver, layers.topology(), ccdParams.eta, ccdParams.layerOrderMinCos);
  for (int f = 0; f < 10; ++f) solver.advanceFrame(hooksSettle);
  TimedLayers timed{layers};
  ClothHookPair<BodyCollider, TimedLayers> hooks{collider, timed};
  const int n = static_cast<int>(sc.bodyFrames.size());
  int frame = 0, direction = 1;  // walk forward, then back (no jump at the end)
  double candidates = 0.0, searches = 0.0, narrow = 0.0, local = 0.0, bound = 0.0;
  double selfCandidates = 0.0, proximity = 0.0, regrids = 0.0;
  double searchMs = 0.0, checkMs = 0.0, passMs = 0.0;
  const long hits0 = layers.hits(), unresolved0 = layers.unresolvedSteps();
  for (auto _ : state) {
    if (frame + direction < 0 || frame + direction >= n) direction = -direction;
    frame += direction;
    collider.setBodyPositions(sc.bodyFrames[frame]);
    solver.advanceFrame(hooks);
    benchmark::DoNotOptimize(solver.state().x.data());
    const ClothCcdStats& st = layers.frameStats();
    candidates += static_cast<double>(st.vtCandidates + st.eeCandidates);
    searches += static_cast<double>(st.searches);
    narrow += static_cast<double>(st.narrowTests);
    searchMs += 1e3 * st.searchSeconds;
    checkMs += 1e3 * st.checkSeconds;
    passMs += 1e3 * st.narrowSeconds;
    local += static_cast<double>(st.localSearches);
    bound += static_cast<double>(st.boundTests);
    selfCandidates += static_cast<double>(st.selfCandidates);
    proximity += static_cast<double>(st.proximityTests);
    regrids += static_cast<double>(st.regrids);
  }
  const double frames = static_cast<double>(state.iterations());
  const double steps = frames * params.stepsPerFrame;
  state.counters["springs_per_s"] =
      benchmark::Counter(steps * solver.springsPerStep(), benchmark::Counter::kIsRate);
  state.counters["cloth_vertices"] = solver.vertexCount();
  state.counters["contacts"] = static_cast<double>(collider.contactCount());
  state.counters["kinetic_J"] = solver.energy().kinetic;
  state.counters["ccd_ms_per_frame"] = 1e3 * timed.seconds / frames;
  state.counters["candidates_per_frame"] = candidates / frames;
  state.counters["self_candidates_per_frame"] = selfCandidates / frames;
  state.counters["searches_per_frame"] = searches / frames;
  state.counters["proximity_per_frame"] = proximity / frames;
  state.counters["regrids_per_frame"] = regrids / frames;
  state.counters["narrow_per_frame"] = narrow / frames;
  state.counters["hits_per_frame"] = static_cast<double>(layers.hits() - hits0) / frames;
  state.counters["unresolved_steps"] = static_cast<double>(layers.unresolvedSteps() - unresolved0);
  state.counters["local_searches_per_frame"] = local / frames;
  state.counters["bound_failed_per_frame"] = bound / frames;
  state.counters["ccd_search_ms_per_frame"] = searchMs / frames;
  state.counters["ccd_check_ms_per_frame"] = checkMs / frames;
  state.counters["ccd_pass_ms_per_frame"] = passMs / frames;
  const std::pair<int, int> end = shirtOverAndInsideTrousers(solver, sc.shirtVertices);
  state.counters["shirt_inside_dressed"] = dressed.second;
  state.counters["inversion_repairs"] = repairs;
  state.counters["shirt_over_trousers_end"] = end.first;
  state.counters["shirt_inside_end"] = end.second;
}
BENCHMARK(BM_ClothFrame_TShirtTrousers_DefaultBodyWalk_WithLayerCcd)
    ->ArgsProduct({{1, 2}, {0, 1}})
    ->ArgNames({"threads", "self"})
    ->Iterations(bench::kWalkFramesThereAndBack)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

/// The scene the former all-pairs collider was measured on (test_cloth_collision's
/// TwoLayersOnASphereStayOrdered): two 19 x 19 sheets (2 cm, 722 vertices), material soft,
/// the upper one landed on the lower one on a sphere (20 frames, untimed), then resting
/// there; body collision + layer CCD. Argument hysteresis_x10: ClothCcdParams::hysteresis
/// times 10 (10: detection at eta, the response to eta; 15: the default). ccd_us_per_step
/// is the collider's own time; per resting step: bound_failed (pairs past the distance
/// bound), exact (pairs to the exact tests: cubic or proximity), narrow (cubics), hits.
void BM_ClothFrame_TwoSheetsOnSphere_WithLayerCcd(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(0)));
  const float r = 0.15f;
  const TriMesh sphere = makeUvSphere(Vec3f::Zero(), r, 16, 32);
  const ClothParams p = ClothParams::forMaterial("soft");
  TriMesh both = makeClothGrid(18, 18, 0.02f, Vec3f(-0.18f, -0.18f, r + 0.01f));
  const TriMesh top = makeClothGrid(18, 18, 0.02f, Vec3f(-0.17f, -0.17f, r + 0.02f));
  const int nb = static_cast<int>(both.vertices.size());
  both.normals.clear();
  for (const Vec3f& v : top.vertices) both.vertices.push_back(v);
  for (const Vec3i& f : top.faces) both.faces.push_back(f + Vec3i::Constant(nb));
  ClothSolver s(ClothModel::fromMesh(both, p.arealDensity()), p);
  BodyCollider body(sphere.faces, sphere.vertices);
  ClothCcdParams ccdParams;
  ccdParams.hysteresis = 0.1f * static_cast<float>(state.range(1));
  ClothLayerCollider layers(s, ccdParams);  // the two sheets are the two components
  ClothHookPair<BodyCollider, ClothLayerCollider> settle{body, layers};
  for (int f = 0; f < 20; ++f) s.advanceFrame(settle);
  TimedLayers timed{layers};
  ClothHookPair<BodyCollider, TimedLayers> hooks{body, timed};
  double candidates = 0.0, narrow = 0.0, exact = 0.0, bound = 0.0;
  const long hits0 = layers.hits(), unresolved0 = layers.unresolvedSteps();
  for (auto _ : state) {
    s.advanceFrame(hooks);
    const ClothCcdStats& st = layers.frameStats();
    candidates += static_cast<double>(st.vtCandidates + st.eeCandidates);
    narrow += static_cast<double>(st.narrowTests);
    exact += static_cast<double>(st.narrowTests + st.proximityTests);
    bound += static_cast<double>(st.boundTests);
  }
  const double frames = static_cast<double>(state.iterations());
  const double steps = frames * p.stepsPerFrame;
  state.counters["ccd_ms_per_frame"] = 1e3 * timed.seconds / frames;
  state.counters["ccd_us_per_step"] = 1e6 * timed.seconds / steps;
  state.counters["candidates_per_frame"] = candidates / frames;
  state.counters["bound_failed_per_step"] = bound / steps;
  state.counters["exact_per_step"] = exact / steps;
  state.counters["narrow_per_step"] = narrow / steps;
  state.counters["hits_per_step"] = static_cast<double>(layers.hits() - hits0) / steps;
  state.counters["unresolved_steps"] = static_cast<double>(layers.unresolvedSteps() - unresolved0);
}
BENCHMARK(BM_ClothFrame_TwoSheetsOnSphere_WithLayerCcd)
    ->ArgsProduct({{1}, {10, 15}})
    ->ArgNames({"threads", "hysteresis_x10"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
BENCHMARK_MAIN();
