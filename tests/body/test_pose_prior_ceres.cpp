// The pose prior inside Ceres: its residual against an independent evaluation of the
// mixture's density (read from the JSON file, inverted and factored by other means), its
// analytic Jacobian against central differences, and minimising the prior alone from a
// strange pose moves it to a likely one.

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "base/Json.h"
#include "body/PosePriorCost.h"
#include "body/Skinning.h"

namespace simulcap {
namespace {

/// r = x: holds a block at 0.
struct ZeroCost {
  template <class T>
  bool operator()(const T* x, T* r) const {
    for (int c = 0; c < 3; ++c) r[c] = x[c];
    return true;
  }
};

PosePrior shippedPrior() {
  return PosePrior::read(std::filesystem::path(SIMULCAP_SOURCE_DIR) / "datasets/body/pose_prior.json");
}

/// The prior's energy E(theta) = min_k [1/2 (theta - mu_k)^T Sigma_k^-1 (theta - mu_k) -
/// log(w_k / sqrt(det Sigma_k))] straight from the file's weights, means and covariances,
/// with an LU inverse and determinant (the prior itself uses Cholesky factors).
struct IndependentPrior {
  std::vector<double> weights;
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> inverses;
  std::vector<double> logDets;
  double minNegLogC = std::numeric_limits<double>::infinity();

  explicit IndependentPrior(const std::filesystem::path& file) {
    const OrderedJson j = readJsonFile(file);
    const int d = 3 * static_cast<int>(j.at("joints").size());
    for (const auto& c : j.at("components")) {
      weights.push_back(c.at("weight").get<double>());
      means.push_back(Eigen::Map<const Eigen::VectorXd>(
          c.at("mean").get<std::vector<double>>().data(), d));
      const std::vector<double> lower = c.at("covariance_lower").get<std::vector<double>>();
      Eigen::MatrixXd cov(d, d);
      for (int a = 0, n = 0; a < d; ++a)
        for (int b = 0; b <= a; ++b, ++n) cov(a, b) = cov(b, a) = lower[n];
      const Eigen::FullPivLU<Eigen::MatrixXd> lu(cov);
      inverses.push_back(lu.inverse());
      logDets.push_back(std::log(lu.determinant()));
      minNegLogC = std::min(minNegLogC, -std::log(weights.back()) + 0.5 * logDets.back());
    }
  }
  /// Component k's term alone.
  double energyOf(const Eigen::VectorXd& t, int k) const {
    const Eigen::VectorXd r = t - means[k];
    return 0.5 * r.dot(inverses[k] * r) - std::log(weights[k]) + 0.5 * logDets[k];
  }
  double energy(const Eigen::VectorXd& t) const {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < weights.size(); ++k) {
      const Eigen::VectorXd r = t - means[k];
      best = std::min(best, 0.5 * r.dot(inverses[k] * r) - std::log(weights[k]) + 0.5 * logDets[k]);
    }
    return best;
  }
};

/// The cost's analytic Jacobian at @p theta against central differences (h = 1e-6) of
/// every @p stride-th parameter.
void expectJacobianMatchesCentralDifferences(const PosePriorCost& cost, const Eigen::VectorXd& theta,
                                             int stride) {
  const int d = static_cast<int>(theta.size());
  const double* params[] = {theta.data()};
  Eigen::VectorXd r(d + 1), rp(d + 1), rm(d + 1);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> jac(d + 1, d);
  double* jacs[] = {jac.data()};
  ASSERT_TRUE(cost.Evaluate(params, r.data(), jacs));
  for (int c = 0; c < d; c += stride) {
    Eigen::VectorXd tp = theta, tm = theta;
    tp[c] += 1e-6, tm[c] -= 1e-6;
    const double* pp[] = {tp.data()};
    const double* pm[] = {tm.data()};
    cost.Evaluate(pp, rp.data(), nullptr);
    cost.Evaluate(pm, rm.data(), nullptr);
    EXPECT_LT(((rp - rm) / 2e-6 - jac.col(c)).norm(), 1e-5) << c;
  }
}

TEST(PosePriorCost, ResidualSquaredIsTheIndependentlyEvaluatedEnergy) {
  const std::filesystem::path file =
      std::filesystem::path(SIMULCAP_SOURCE_DIR) / "datasets/body/pose_prior.json";
  const PosePrior prior = PosePrior::read(file);
  const IndependentPrior ref(file);
  ASSERT_EQ(static_cast<int>(ref.weights.size()), prior.componentCount());
  const double w = 0.1;  // sqrt of an energy weight
  PosePriorCost cost(prior, w);
  const int d = prior.dimension();
  // At each component's mean, between two means and at a strange pose: |r|^2 / w^2 is the
  // energy minus its constant floor min_k(-log c_k), and prior.energy agrees.
  std::vector<Eigen::VectorXd> thetas;
  for (int k = 0; k < prior.componentCount(); ++k) thetas.push_back(prior.mean(k));
  thetas.push_back(0.5 * (prior.mean(0) + prior.mean(1)));
  thetas.push_back(Eigen::VectorXd::Constant(d, 0.4));
  for (int k = 0; k < 5; ++k) {
    Eigen::VectorXd t(d);
    for (int i = 0; i < d; ++i) t[i] = 0.3 * std::sin(1.7 * i + 2.3 * k);
    thetas.push_back(t);
  }
  Eigen::VectorXd r(d + 1);
  for (const Eigen::VectorXd& theta : thetas) {
    const double* params[] = {theta.data()};
    ASSERT_TRUE(cost.Evaluate(params, r.data(), nullptr));
    const double e = ref.energy(theta);
    EXPECT_NEAR(r.squaredNorm() / (w * w), e - ref.minNegLogC, 1e-6 * (1.0 + std::abs(e)));
    EXPECT_NEAR(prior.energy(theta), e, 1e-6 * (1.0 + std::abs(e)));
  }
}

TEST(PosePriorCost, AFixedComponentKeepsItsTermWhereTheMinimumSwitches) {
  const std::filesystem::path file =
      std::filesystem::path(SIMULCAP_SOURCE_DIR) / "datasets/body/pose_prior.json";
  const PosePrior prior = PosePrior::read(file);
  const IndependentPrior ref(file);
  const int d = prior.dimension();
  // Two poses whose minimising components differ (the means of two components).
  int ka = -1, kb = -1, a = 0, b = 1;
  for (; b < prior.componentCount(); ++b) {
    prior.energy(prior.mean(a), &ka);
    prior.energy(prior.mean(b), &kb);
    if (ka != kb) break;
  }
  ASSERT_NE(ka, kb);
  const Eigen::VectorXd ta = prior.mean(a), tb = prior.mean(b);
  const double w = 0.2;
  PosePriorCost fixedCost(prior, w), freeCost(prior, w);
  fixedCost.fixComponent(ka);  // "the outer iteration started at ta"
  EXPECT_EQ(fixedCost.fixedComponent(), ka);
  Eigen::VectorXd r(d + 1), rf(d + 1);
  const double* at[] = {tb.data()};
  ASSERT_TRUE(fixedCost.Evaluate(at, r.data(), nullptr));
  ASSERT_TRUE(freeCost.Evaluate(at, rf.data(), nullptr));
  // At tb the fixed cost is still component ka's term, the free one has switched to kb.
  EXPECT_NEAR(r.squaredNorm() / (w * w), ref.energyOf(tb, ka) - ref.minNegLogC,
              1e-6 * (1.0 + std::abs(ref.energyOf(tb, ka))));
  EXPECT_NEAR(rf.squaredNorm() / (w * w), ref.energyOf(tb, kb) - ref.minNegLogC,
              1e-6 * (1.0 + std::abs(ref.energyOf(tb, kb))));
  EXPECT_GT(r.squaredNorm(), rf.squaredNorm());
  // Its Jacobian is that of component ka there (central differences of the fixed cost).
  expectJacobianMatchesCentralDifferences(fixedCost, tb, 7);
  fixedCost.fixComponent(-1);  // back to the minimum
  ASSERT_TRUE(fixedCost.Evaluate(at, r.data(), nullptr));
  EXPECT_EQ(r, rf);
  EXPECT_THROW(fixedCost.fixComponent(prior.componentCount()), std::invalid_argument);
}

TEST(PosePriorCost, AnalyticJacobianMatchesCentralDifferences) {
  const PosePrior prior = shippedPrior();
  PosePriorCost cost(prior, 0.1);
  const int d = prior.dimension();
  const Eigen::VectorXd theta = 0.5 * prior.mean(0) + 0.05 * Eigen::VectorXd::Ones(d);
  expectJacobianMatchesCentralDifferences(cost, theta, 1);
}

TEST(PosePriorCost, MinimisingThePriorFindsALikelyPose) {
  const PosePrior prior = shippedPrior();
  Eigen::VectorXd theta = Eigen::VectorXd::Constant(prior.dimension(), 0.8);
  const double before = prior.energy(theta);
  ceres::Problem problem;
  problem.AddResidualBlock(new PosePriorCost(prior), nullptr, theta.data());
  ceres::Solver::Options options;
  options.max_num_iterations = 50;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  EXPECT_LT(prior.energy(theta), before - 100.0) << summary.BriefReport();
  int k = -1;
  prior.energy(theta, &k);
  EXPECT_LT((theta - prior.mean(k)).norm(), 1e-3);  // the mode of its component
}


/// A linearisation pose: component 0's mean on the prior joints, a turned root.
BodyPose poseAtMean(const PosePrior& prior, int k, double offset) {
  BodyPose pose;
  const std::vector<int>& joints = prior.joints();
  for (std::size_t j = 0; j < joints.size(); ++j) {
    pose.rotations[joints[j]] = prior.mean(k).segment<3>(3 * j) + Eigen::Vector3d::Constant(offset);
  }
  pose.rotations[0] = Eigen::Vector3d(0.1, 2.9, 0.05);
  return pose;
}

/// Increments for every prior joint (3 each), deterministic.
std::vector<Eigen::Vector3d> someIncrements(int n, double scale) {
  std::vector<Eigen::Vector3d> d(n);
  for (int j = 0; j < n; ++j) d[j] = scale * Eigen::Vector3d(std::sin(1.1 * j), std::cos(0.7 * j + 1), std::sin(0.3 * j + 2));
  return d;
}

TEST(PosePriorIncrementCost, ResidualIsTheIndependentPriorAtTheIncrementedPose) {
  const std::filesystem::path file =
      std::filesystem::path(SIMULCAP_SOURCE_DIR) / "datasets/body/pose_prior.json";
  const PosePrior prior = PosePrior::read(file);
  const IndependentPrior ref(file);
  const BodyPose pose = poseAtMean(prior, 0, 0.05);
  const PoseLinearization lin = PoseLinearization::at(pose);
  const int n = static_cast<int>(prior.joints().size()), d = prior.dimension();
  const double w = 0.1;
  PosePriorIncrementCost cost(prior, lin, w);
  ASSERT_EQ(cost.parameter_block_sizes().size(), static_cast<std::size_t>(n));
  for (double scale : {0.0, 0.05, 0.3}) {
    const std::vector<Eigen::Vector3d> inc = someIncrements(n, scale);
    std::vector<const double*> params;
    double full[75] = {};
    for (int j = 0; j < n; ++j) {
      params.push_back(inc[j].data());
      for (int c = 0; c < 3; ++c) full[3 * prior.joints()[j] + c] = inc[j][c];
    }
    Eigen::VectorXd r(d + 1);
    ASSERT_TRUE(cost.Evaluate(params.data(), r.data(), nullptr));
    BodyPose moved = pose;
    applyPoseIncrement(full, moved);  // the step a solver takes
    const double e = ref.energy(prior.select(moved));
    EXPECT_NEAR(r.squaredNorm() / (w * w), e - ref.minNegLogC, 1e-6 * (1 + std::abs(e))) << scale;
  }
}

TEST(PosePriorIncrementCost, BlockJacobiansMatchCentralDifferencesAtZeroAndAway) {
  const PosePrior prior = shippedPrior();
  const PoseLinearization lin = PoseLinearization::at(poseAtMean(prior, 1, -0.1));
  const int n = static_cast<int>(prior.joints().size()), d = prior.dimension();
  PosePriorIncrementCost cost(prior, lin, 0.3);
  int k = -1;
  prior.energy(prior.select(lin.pose), &k);
  cost.fixComponent(k);  // no switch of the minimum inside the differences
  for (double scale : {0.0, 0.2}) {
    std::vector<Eigen::Vector3d> inc = someIncrements(n, scale);
    std::vector<const double*> params;
    for (int j = 0; j < n; ++j) params.push_back(inc[j].data());
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> jac(n);
    std::vector<double*> jacs;
    for (int j = 0; j < n; ++j) {
      jac[j].resize(d + 1, 3);
      jacs.push_back(jac[j].data());
    }
    Eigen::VectorXd r(d + 1), rp(d + 1), rm(d + 1);
    ASSERT_TRUE(cost.Evaluate(params.data(), r.data(), jacs.data()));
    for (int j = 0; j < n; ++j) {
      for (int c = 0; c < 3; ++c) {
        const double keep = inc[j][c];
        inc[j][c] = keep + 1e-6;
        cost.Evaluate(params.data(), rp.data(), nullptr);
        inc[j][c] = keep - 1e-6;
        cost.Evaluate(params.data(), rm.data(), nullptr);
        inc[j][c] = keep;
        EXPECT_LT(((rp - rm) / 2e-6 - jac[j].col(c)).norm(), 1e-5 * (1 + jac[j].col(c).norm()))
            << "block " << j << " column " << c << " scale " << scale;
      }
    }
  }
}

TEST(PosePriorIncrementCost, SitsBesidePerJointBlocksAndOuterIterationsReachAMode) {
  // A problem on the tracker's layout: one 3-D increment block per joint (root included,
  // which only a data term sees) and the prior on its joints' blocks. Outer iterations
  // re-linearise at the result, reset the blocks to 0 and fix k* of the new pose.
  const PosePrior prior = shippedPrior();
  BodyPose pose = poseAtMean(prior, 2, 0.35);
  const double before = prior.energy(prior.select(pose));
  PoseLinearization lin = PoseLinearization::at(pose);
  std::array<Eigen::Vector3d, kJointCount> blocks;
  for (int outer = 0; outer < 6; ++outer) {
    for (auto& b : blocks) b.setZero();
    ceres::Problem problem;
    auto* cost = new PosePriorIncrementCost(prior, lin, 1.0);
    int k = -1;
    prior.energy(prior.select(lin.pose), &k);
    cost->fixComponent(k);
    std::vector<double*> params;
    for (int j : prior.joints()) params.push_back(blocks[j].data());
    problem.AddResidualBlock(cost, nullptr, params);
    // The root's block beside them, held by a data term of its own (here: stay at 0).
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ZeroCost, 3, 3>(new ZeroCost),
                             nullptr, blocks[0].data());
    ceres::Solver::Options options;
    options.max_num_iterations = 20;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
    double delta[75] = {};
    for (int j = 0; j < kJointCount; ++j)
      for (int c = 0; c < 3; ++c) delta[3 * j + c] = blocks[j][c];
    pose = lin.apply(delta);
    lin = PoseLinearization::at(pose);
  }
  EXPECT_LT(prior.energy(prior.select(pose)), before - 10.0);
  int k = -1;
  prior.energy(prior.select(pose), &k);
  EXPECT_LT((prior.select(pose) - prior.mean(k)).norm(), 1e-3);  // the mode of its component
  EXPECT_LT((pose.rotations[0] - Eigen::Vector3d(0.1, 2.9, 0.05)).norm(), 1e-9);
}

}  // namespace
}  // namespace simulcap
