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

namespace simulcap {
namespace {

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
  double energy(const Eigen::VectorXd& t) const {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < weights.size(); ++k) {
      const Eigen::VectorXd r = t - means[k];
      best = std::min(best, 0.5 * r.dot(inverses[k] * r) - std::log(weights[k]) + 0.5 * logDets[k]);
    }
    return best;
  }
};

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

TEST(PosePriorCost, AnalyticJacobianMatchesCentralDifferences) {
  const PosePrior prior = shippedPrior();
  PosePriorCost cost(prior, 0.1);
  const int d = prior.dimension();
  Eigen::VectorXd theta = 0.5 * prior.mean(0) + 0.05 * Eigen::VectorXd::Ones(d);
  const double* params[] = {theta.data()};
  Eigen::VectorXd r(d + 1), rp(d + 1), rm(d + 1);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> jac(d + 1, d);
  double* jacs[] = {jac.data()};
  ASSERT_TRUE(cost.Evaluate(params, r.data(), jacs));
  for (int c = 0; c < d; ++c) {
    Eigen::VectorXd tp = theta, tm = theta;
    tp[c] += 1e-6, tm[c] -= 1e-6;
    const double* pp[] = {tp.data()};
    const double* pm[] = {tm.data()};
    cost.Evaluate(pp, rp.data(), nullptr);
    cost.Evaluate(pm, rm.data(), nullptr);
    EXPECT_LT(((rp - rm) / 2e-6 - jac.col(c)).norm(), 1e-5) << c;
  }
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

}  // namespace
}  // namespace simulcap
