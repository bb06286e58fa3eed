// The pose prior inside Ceres: analytic Jacobian = numeric one, and minimising the prior
// alone from a strange pose moves it to a likely one.

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "body/PosePriorCost.h"

namespace simulcap {
namespace {

PosePrior shippedPrior() {
  return PosePrior::read(std::filesystem::path(SIMULCAP_SOURCE_DIR) / "datasets/body/pose_prior.json");
}

TEST(PosePriorCost, MatchesCeresNumericDifferentiation) {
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
