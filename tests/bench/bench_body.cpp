// Speed of the tracker's hot path: linear blend skinning plus the analytic Jacobians
// (pose increments, shape) for every vertex of a ~10k-vertex body with 10 shape
// coefficients and 4 influences per vertex (procedural, SMPL-like skeleton).
// Run with --benchmark_filter=BodyLbs; the argument is the TBB thread count.

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <random>

#include "body/BodyModel.h"
#include "body/Skinning.h"

namespace {

using namespace simulcap;

constexpr int kBenchVertices = 10008;  // 417 per joint
constexpr int kBenchShapes = 10;

BodyModel benchBody() {
  static const double joints[kJointCount][3] = {
      {0, 0.95, 0},      {0.09, 0.87, 0},    {-0.09, 0.87, 0}, {0, 1.05, 0},     {0.10, 0.50, 0},
      {-0.10, 0.50, 0},  {0, 1.18, 0},       {0.10, 0.10, 0},  {-0.10, 0.10, 0}, {0, 1.25, 0},
      {0.11, 0.03, 0.1}, {-0.11, 0.03, 0.1}, {0, 1.48, 0},     {0.08, 1.40, 0},  {-0.08, 1.40, 0},
      {0, 1.60, 0},      {0.18, 1.42, 0},    {-0.18, 1.42, 0}, {0.45, 1.42, 0},  {-0.45, 1.42, 0},
      {0.70, 1.42, 0},   {-0.70, 1.42, 0},   {0.79, 1.42, 0},  {-0.79, 1.42, 0}};
  int firstChild[kJointCount];
  for (int k = 0; k < kJointCount; ++k) firstChild[k] = -1;
  for (int k = kJointCount - 1; k > 0; --k) firstChild[kJointParents[k]] = k;

  std::mt19937 rng(2024);
  std::uniform_real_distribution<float> uni(-1.0f, 1.0f), pos(0.05f, 1.0f);
  BodyModel m;
  m.name = "bench";
  for (int i = 0; i < kBenchVertices; ++i) {
    const int k = i % kJointCount;
    const int p = std::max(kJointParents[k], 0);
    const int c = firstChild[k] >= 0 ? firstChild[k] : std::max(kJointParents[p], 0);
    const int o = (k * 7 + i) % kJointCount;
    m.templateVertices.emplace_back(joints[k][0] + 0.06f * uni(rng),
                                    joints[k][1] + 0.06f * uni(rng),
                                    joints[k][2] + 0.06f * uni(rng));
    float w[4] = {pos(rng) + 1.0f, pos(rng), pos(rng), pos(rng)};
    const float sum = w[0] + w[1] + w[2] + w[3];
    m.skinJoints.push_back({k, p, c, o});
    m.skinWeights.push_back({w[0] / sum, w[1] / sum, w[2] / sum, 0.0f});
    m.skinWeights.back()[3] =
        1.0f - m.skinWeights.back()[0] - m.skinWeights.back()[1] - m.skinWeights.back()[2];
    m.partLabels.push_back(BodyPart::kTorso);
  }
  for (int k = 0; k < kJointCount; ++k) {
    for (int v = 0; v < 8; ++v) m.jointRegressor[k].emplace_back(k + kJointCount * v, 0.125f);
  }
  m.shapeDirs = 0.01f * Eigen::MatrixXf::Random(3 * kBenchVertices, kBenchShapes);
  for (int s = 0; s < kBenchShapes; ++s) m.shapeNames.push_back("beta_" + std::to_string(s));
  return m;
}

BodyPose benchPose() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-0.5, 0.5);
  BodyPose pose;
  for (auto& r : pose.rotations) r = Eigen::Vector3d(uni(rng), uni(rng), uni(rng));
  pose.translation = Eigen::Vector3d(0.1, 0.0, 2.5);
  return pose;
}

void lbs(benchmark::State& state, unsigned outputs, bool changeShape) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(0)));
  static const SkinningModel model = SkinningModel::prepare(benchBody());
  SkinningWorkspace ws(model);
  BodyPose pose = benchPose();
  const Eigen::VectorXd betaA = Eigen::VectorXd::Constant(kBenchShapes, 0.5);
  const Eigen::VectorXd betaB = Eigen::VectorXd::Constant(kBenchShapes, -0.5);
  int iteration = 0;
  for (auto _ : state) {
    pose.rotations[kLeftElbow].x() += 1e-6;  // a new pose every call, as in Gauss-Newton
    skinBody(model, pose, changeShape && (++iteration & 1) ? betaB : betaA, ws, outputs);
    benchmark::DoNotOptimize(ws.vertices.data());
    benchmark::ClobberMemory();
  }
  state.counters["vertices"] = model.vertexCount;
  state.counters["chain_per_vertex"] =
      static_cast<double>(model.chainEntryCount()) / model.vertexCount;
}

/// LBS + pose and shape Jacobians, shape unchanged between calls (rest vertices cached).
void BM_BodyLbsJacobian(benchmark::State& state) { lbs(state, kSkinAllJacobians, false); }
/// Same with a new shape every call (v_rest = T + S beta and J recomputed too).
void BM_BodyLbsJacobianNewShape(benchmark::State& state) { lbs(state, kSkinAllJacobians, true); }
/// LBS + pose Jacobian only (shape fixed during tracking).
void BM_BodyLbsPoseJacobian(benchmark::State& state) { lbs(state, kSkinPoseJacobian, false); }
/// Posed vertices only.
void BM_BodyLbsVertices(benchmark::State& state) { lbs(state, kSkinVertices, false); }

}  // namespace

BENCHMARK(BM_BodyLbsJacobian)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_BodyLbsJacobianNewShape)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_BodyLbsPoseJacobian)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_BodyLbsVertices)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
