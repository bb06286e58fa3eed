#include <gtest/gtest.h>

#include <random>

#include "Expect.h"
#include "TempDir.h"
#include "base/Files.h"
#include "body/DefaultBody.h"
#include "body/PosePrior.h"
#include "body/Retarget.h"

namespace simulcap {
namespace {

/// @brief Samples of a two-cluster mixture over joints {left_knee, right_knee}.
Eigen::MatrixXd twoClusters(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd x(6, n);
  for (int i = 0; i < n; ++i) {
    const bool bent = i % 3 == 0;  // weight 1/3
    Eigen::VectorXd mu(6);
    mu << (bent ? 1.2 : 0.1), 0, 0, (bent ? 1.0 : 0.05), 0, 0;
    for (int r = 0; r < 6; ++r) x(r, i) = mu[r] + (bent ? 0.05 : 0.1) * g(rng);
  }
  return x;
}

const std::vector<int> kKnees = {kLeftKnee, kRightKnee};

PosePriorFitOptions twoComponents() {
  PosePriorFitOptions o;
  o.components = 2;
  o.shrinkage = 0.0;
  o.varianceFloor = 1e-6;
  return o;
}

TEST(PosePrior, RecoversAKnownMixture) {
  const PosePrior p = PosePrior::fit(twoClusters(3000, 1), kKnees, twoComponents());
  ASSERT_EQ(p.componentCount(), 2);
  const int bent = p.mean(0)[0] > p.mean(1)[0] ? 0 : 1;
  EXPECT_NEAR(p.weights()[bent], 1.0 / 3.0, 0.01);
  EXPECT_NEAR(p.mean(bent)[0], 1.2, 0.01);
  EXPECT_NEAR(p.mean(bent)[3], 1.0, 0.01);
  EXPECT_NEAR(p.mean(1 - bent)[0], 0.1, 0.01);
  Eigen::VectorXd typical(6), odd(6);
  typical << 0.1, 0, 0, 0.05, 0, 0;
  odd << -1.5, 0.8, 0, 2.0, -1, 0;
  EXPECT_LT(p.energy(typical), p.energy(odd) - 50.0);
}

TEST(PosePrior, ResidualSquaredIsEnergyAndJacobianMatchesFiniteDifferences) {
  const PosePrior p = PosePrior::fit(twoClusters(600, 2), kKnees, twoComponents());
  double minConst = 1e300;  // m = min_k -log c_k = E at the best component's mean
  for (int k = 0; k < 2; ++k) minConst = std::min(minConst, p.energy(p.mean(k)));
  Eigen::VectorXd theta(6);
  theta << 0.3, 0.1, -0.2, 0.2, 0.05, 0.1;
  Eigen::VectorXd r(7);
  Eigen::Matrix<double, 7, 6, Eigen::RowMajor> jac;
  p.residual(theta.data(), r.data(), jac.data());
  EXPECT_NEAR(r.squaredNorm(), p.energy(theta) - minConst, 1e-9);
  for (int c = 0; c < 6; ++c) {
    const double h = 1e-6;
    Eigen::VectorXd a = theta, b = theta;
    a[c] += h, b[c] -= h;
    Eigen::VectorXd ra(7), rb(7);
    p.residual(a.data(), ra.data(), nullptr);
    p.residual(b.data(), rb.data(), nullptr);
    const Eigen::VectorXd fd = (ra - rb) / (2 * h);
    EXPECT_LT((fd - jac.col(c)).norm(), 1e-6 * (1 + fd.norm())) << c;
  }
}

TEST(PosePrior, FileRoundTripAndBadFiles) {
  test::TempDir tmp;
  const PosePrior p = PosePrior::fit(twoClusters(600, 3), kKnees, twoComponents());
  p.write(tmp / "prior.json");
  const PosePrior q = PosePrior::read(tmp / "prior.json");
  Eigen::VectorXd theta(6);
  theta << 0.5, -0.1, 0.2, 0.4, 0.0, -0.3;
  EXPECT_NEAR(q.energy(theta), p.energy(theta), 1e-9 * std::abs(p.energy(theta)));
  EXPECT_EQ(q.joints(), kKnees);

  writeTextAtomic(tmp / "other.json", R"({"format": "something"})");
  test::expectInputError([&] { PosePrior::read(tmp / "other.json"); }, tmp / "other.json",
                         "not a simulcap pose prior");
  writeTextAtomic(tmp / "short.json", R"({"format": "simulcap-pose-prior", "joints": ["left_knee"],
    "components": [{"weight": 1.0, "mean": [0, 0], "covariance_lower": [1, 0, 1, 0, 0, 1]}]})");
  test::expectInputError([&] { PosePrior::read(tmp / "short.json"); }, tmp / "short.json",
                         "mean needs 3 numbers");
  writeTextAtomic(tmp / "nonspd.json", R"({"format": "simulcap-pose-prior", "joints": ["left_knee"],
    "components": [{"weight": 1.0, "mean": [0, 0, 0], "covariance_lower": [1, 2, 1, 0, 0, 1]}]})");
  test::expectInputError([&] { PosePrior::read(tmp / "nonspd.json"); }, tmp / "nonspd.json",
                         "not positive definite");
  writeTextAtomic(tmp / "badjoint.json", R"({"format": "simulcap-pose-prior", "joints": ["tail"],
    "components": []})");
  test::expectInputError([&] { PosePrior::read(tmp / "badjoint.json"); }, tmp / "badjoint.json",
                         "unknown joint name");
}

TEST(PosePrior, DefaultJointsSkipRootAndHands) {
  const std::vector<int> j = PosePrior::defaultJoints();
  EXPECT_EQ(j.size(), 21u);
  EXPECT_EQ(std::count(j.begin(), j.end(), kPelvis), 0);
  EXPECT_EQ(std::count(j.begin(), j.end(), kLeftHand), 0);
  EXPECT_EQ(std::count(j.begin(), j.end(), kLeftWrist), 1);
}

std::vector<PoseSequence> cmuClips() {
  std::vector<PoseSequence> clips;
  RetargetOptions options;
  options.targetFps = 30;
  for (const char* name : {"02_01.bvh", "01_14.bvh", "131_01.bvh", "131_03.bvh"}) {
    clips.push_back(importBvh(fs::path(SIMULCAP_CMU_DIR) / name, defaultBodyGeneratorJoints(),
                              options));
    clips.back().source = name;
  }
  return clips;
}

TEST(PosePrior, LeftOutCmuClipsScoreFarBetterThanRandomRotations) {
  const auto folds = leaveOneClipOut(cmuClips(), PosePrior::defaultJoints(), 2);
  ASSERT_EQ(folds.size(), 4u);
  for (const PosePriorFold& f : folds) {
    EXPECT_GT(f.frames, 20) << f.heldOut;
    // Energies are negative log-likelihoods up to a constant: the held-out motion must sit
    // orders of magnitude below random joint rotations, and practically none of its frames
    // may score like a random pose.
    EXPECT_LT(f.medianHeldOut, f.medianRandom / 20) << f.heldOut;
    EXPECT_LT(f.worseThanRandom, 0.01) << f.heldOut;
  }
}

TEST(PosePrior, ShippedPriorLoadsAndPrefersRealMotion) {
  const PosePrior prior =
      PosePrior::read(fs::path(SIMULCAP_SOURCE_DIR) / "datasets/body/pose_prior.json");
  EXPECT_EQ(prior.componentCount(), 8);
  EXPECT_EQ(prior.joints(), PosePrior::defaultJoints());
  const Eigen::MatrixXd walk = posePriorSamples({cmuClips()[0]}, prior.joints(), 1);
  const Eigen::MatrixXd random = randomRotationSamples(21, 200, 3);
  double walkMean = 0, randomMean = 0;
  for (Eigen::Index i = 0; i < walk.cols(); ++i) walkMean += prior.energy(walk.col(i)) / walk.cols();
  for (Eigen::Index i = 0; i < random.cols(); ++i) randomMean += prior.energy(random.col(i)) / random.cols();
  EXPECT_LT(walkMean, randomMean / 20);
}

}  // namespace
}  // namespace simulcap
