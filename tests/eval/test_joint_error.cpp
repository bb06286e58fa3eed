// MPJPE and PA-MPJPE: a translated set, a similarity-transformed set (alignment recovered),
// a mirrored set (no reflection allowed), optimality of the alignment, sequences, bad input.

#include "eval/JointError.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <random>
#include <stdexcept>

namespace simulcap {
namespace {

/// 24 joints spread over a 1.7 m body-sized box, fixed seed.
JointSet randomJoints(unsigned seed, int n = 24) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  JointSet j(n, 3);
  for (int k = 0; k < n; ++k)
    j.row(k) = Eigen::RowVector3d(0.5 * u(rng), 1.7 * u(rng), 0.3 * u(rng));
  return j;
}

double squaredError(const JointSet& a, const JointSet& b) { return (a - b).squaredNorm(); }

TEST(JointError, TranslatedSetHasTheTranslationAsMpjpe) {
  const JointSet gt = randomJoints(1);
  const Eigen::RowVector3d t(0.03, -0.04, 0.12);  // |t| = 0.13
  const JointSet pred = gt.rowwise() + t;
  EXPECT_NEAR(mpjpe(pred, gt), 0.13, 1e-12);
  const Eigen::VectorXd e = jointErrors(pred, gt);
  ASSERT_EQ(e.size(), 24);
  EXPECT_NEAR(e.minCoeff(), 0.13, 1e-12);
  EXPECT_NEAR(e.maxCoeff(), 0.13, 1e-12);
  EXPECT_NEAR(paMpjpe(pred, gt), 0.0, 1e-12);
  EXPECT_EQ(mpjpe(gt, gt), 0.0);
}

TEST(JointError, SimilarityTransformedSetIsAlignedExactly) {
  const JointSet gt = randomJoints(2);
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  const double s = 1.3;
  const Eigen::Vector3d t(0.4, -0.1, 2.0);
  Similarity forward;
  forward.scale = s, forward.rotation = r, forward.translation = t;
  const JointSet pred = forward.apply(gt);
  EXPECT_GT(mpjpe(pred, gt), 0.5);  // far off before alignment
  Similarity back;
  EXPECT_NEAR(paMpjpe(pred, gt, &back), 0.0, 1e-10);
  // pred = s R gt + t, so gt = (1/s) R^T (pred - t).
  EXPECT_NEAR(back.scale, 1 / s, 1e-12);
  EXPECT_LT((back.rotation - r.transpose()).norm(), 1e-12);
  EXPECT_LT((back.translation - (-(1 / s) * r.transpose() * t)).norm(), 1e-12);
  EXPECT_NEAR(back.rotation.determinant(), 1.0, 1e-12);
}

TEST(JointError, MirroredSetIsNotAlignedByAReflection) {
  // A mirror image cannot be rotated onto the original: PA-MPJPE stays clearly above 0.
  const JointSet gt = randomJoints(3);
  JointSet mirrored = gt;
  mirrored.col(0) *= -1;
  Similarity sim;
  EXPECT_GT(paMpjpe(mirrored, gt, &sim), 0.01);
  EXPECT_NEAR(sim.rotation.determinant(), 1.0, 1e-12);
}

TEST(JointError, AlignmentMinimisesTheSquaredError) {
  // Noisy joints: any perturbation of the optimal (s, R, t) raises the summed squared error.
  const JointSet gt = randomJoints(4);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.02);
  JointSet pred = gt;
  for (int k = 0; k < pred.rows(); ++k)
    pred.row(k) += Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
  const Similarity best = procrustesAlign(pred, gt);
  const double e0 = squaredError(best.apply(pred), gt);
  EXPECT_GT(e0, 0.0);
  EXPECT_LE(e0, squaredError(pred, gt));
  for (int axis = 0; axis < 3; ++axis) {
    for (double eps : {-1e-3, 1e-3}) {
      Similarity p = best;
      p.rotation = Eigen::AngleAxisd(eps, Eigen::Vector3d::Unit(axis)) * best.rotation;
      EXPECT_GT(squaredError(p.apply(pred), gt), e0);
      p = best;
      p.translation[axis] += eps;
      EXPECT_GT(squaredError(p.apply(pred), gt), e0);
    }
  }
  for (double ds : {0.999, 1.001}) {
    Similarity p = best;
    p.scale *= ds;
    EXPECT_GT(squaredError(p.apply(pred), gt), e0);
  }
}

TEST(JointError, SequenceMeansArePerFrameMeans) {
  const JointSet gt = randomJoints(6, 5);
  std::vector<JointSet> pred, truth;
  for (double d : {0.01, 0.02, 0.06}) {
    truth.push_back(gt);
    pred.push_back(gt.rowwise() + Eigen::RowVector3d(0, 0, d));
  }
  const JointErrorSeries s = sequenceJointErrors(pred, truth);
  ASSERT_EQ(s.mpjpe.size(), 3u);
  ASSERT_EQ(s.pa_mpjpe.size(), 3u);
  EXPECT_NEAR(s.mpjpe[0], 0.01, 1e-12);
  EXPECT_NEAR(s.mpjpe[2], 0.06, 1e-12);
  EXPECT_NEAR(s.mean_mpjpe, 0.03, 1e-12);
  EXPECT_NEAR(s.mean_pa_mpjpe, 0.0, 1e-12);
}

TEST(JointError, ToJointSetFromContainers) {
  const std::array<Eigen::Vector3d, 2> a = {Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(4, 5, 6)};
  const JointSet j = toJointSet(a);
  ASSERT_EQ(j.rows(), 2);
  EXPECT_EQ(j(1, 2), 6.0);
  const std::vector<Eigen::Vector3f> f = {Eigen::Vector3f(0.5f, 0, 0)};
  EXPECT_EQ(toJointSet(f)(0, 0), 0.5);
}

TEST(JointError, BadInputThrows) {
  const JointSet a = randomJoints(7, 4), b = randomJoints(8, 5);
  EXPECT_THROW(mpjpe(a, b), std::invalid_argument);
  EXPECT_THROW(mpjpe(JointSet(0, 3), JointSet(0, 3)), std::invalid_argument);
  JointSet nan = a;
  nan(2, 1) = std::nan("");
  EXPECT_THROW(mpjpe(nan, a), std::invalid_argument);
  EXPECT_THROW(paMpjpe(a, nan), std::invalid_argument);
  const JointSet same = JointSet::Ones(4, 3);  // all joints coincide: no scale defined
  EXPECT_THROW(paMpjpe(same, a), std::invalid_argument);
  EXPECT_THROW(sequenceJointErrors({a}, {a, a}), std::invalid_argument);
  EXPECT_THROW(sequenceJointErrors({}, {}), std::invalid_argument);
  try {
    sequenceJointErrors({a, a}, {a, b});
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("frame 1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace simulcap
