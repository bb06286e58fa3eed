// Stage mesh's kernels on the default body in the A-pose (its level set at 5 mm as the fused
// TSDF, every band voxel observed): oriented points, Poisson reconstruction at depth 8, the
// remeshing to 2 cm, the checks.
#include <benchmark/benchmark.h>

#include <openvdb/tools/MeshToVolume.h>

#include "body/BodyMesh.h"
#include "body/DefaultBody.h"
#include "mesh/Remesh.h"
#include "volume/PoissonSurface.h"

namespace simulcap {
namespace {

struct Input {
  openvdb::FloatGrid::Ptr tsdf, weight;
  OrientedPoints points;
  TriMesh poisson, remeshed;
};

const Input& input() {
  static const Input in = [] {
    openvdb::initialize();
    Input r;
    const TriMesh body = posedBodyMesh(makeDefaultBody(), aPose(), Eigen::VectorXd());
    std::vector<openvdb::Vec3s> p;
    std::vector<openvdb::Vec3I> t;
    for (const Vec3f& v : body.vertices) p.emplace_back(v.x(), v.y(), v.z());
    for (const Vec3i& f : body.faces) t.emplace_back(f[0], f[1], f[2]);
    const auto xform = openvdb::math::Transform::createLinearTransform(0.005);
    r.tsdf = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xform, p, t, 4.0f);
    r.weight = openvdb::FloatGrid::create(0.0f);
    r.weight->setTransform(xform);
    r.weight->tree().topologyUnion(r.tsdf->tree());
    for (auto it = r.weight->tree().beginValueOn(); it; ++it) it.setValue(10.0f);
    r.points = orientedPointsOf(*r.tsdf, *r.weight, 1.0f);
    r.poisson = poissonSurface(r.points, PoissonParams());
    r.remeshed = remeshIsotropic(r.poisson, 0.022, 3);
    return r;
  }();
  return in;
}

void BM_OrientedPoints(benchmark::State& state) {
  const Input& in = input();
  for (auto _ : state) benchmark::DoNotOptimize(orientedPointsOf(*in.tsdf, *in.weight, 1.0f));
  state.counters["points"] = static_cast<double>(in.points.points.size());
}

void BM_PoissonDepth8(benchmark::State& state) {
  const Input& in = input();
  PoissonStats s;
  for (auto _ : state) benchmark::DoNotOptimize(poissonSurface(in.points, PoissonParams(), &s));
  state.counters["domain_voxels"] = s.domainVoxels;
  state.counters["solve_s"] = s.solveS;
  state.counters["faces"] = static_cast<double>(in.poisson.faces.size());
}

void BM_Remesh2cm(benchmark::State& state) {
  const Input& in = input();
  for (auto _ : state) benchmark::DoNotOptimize(remeshIsotropic(in.poisson, 0.022, 3));
  state.counters["faces"] = static_cast<double>(in.remeshed.faces.size());
}

void BM_MeshChecks(benchmark::State& state) {
  const Input& in = input();
  for (auto _ : state) benchmark::DoNotOptimize(meshReport(in.remeshed, 0.02, 0.3, true));
}

BENCHMARK(BM_OrientedPoints)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PoissonDepth8)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Remesh2cm)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MeshChecks)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace simulcap

BENCHMARK_MAIN();
