// The tracker's terms (TrackingTerms.h): every row against central differences of the
// skinned body under applyPoseIncrement, the normal equations' step against Ceres on the
// same problem, and Eq. 2's behind term moving a body behind a plane.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>

#include "BodyAndPrior.h"
#include "RenderedBody.h"
#include "body/DefaultBody.h"
#include "body/Kinematics.h"
#include "track/BodyTracker.h"

namespace simulcap {
namespace {

class TrackingTerms : public test::BodyAndPriorTest {};

BodyPose somePose() {
  BodyPose p;
  for (int k = 0; k < kJointCount; ++k) {
    p.rotations[k] = 0.3 * Eigen::Vector3d(std::sin(1.3 * k + 0.2), std::cos(0.7 * k), std::sin(2.1 * k));
  }
  p.rotations[0] = Eigen::Vector3d(0.1, 2.5, 0.05);
  p.translation = Eigen::Vector3d(0.05, 0.02, -0.1);
  return p;
}

TEST_F(TrackingTerms, PointRowsMatchCentralDifferencesOfTheSkinnedBody) {
  const SkinningModel skin = SkinningModel::prepare(model());
  SkinningWorkspace ws(skin), probe(skin);
  const BodyPose pose = somePose();
  skinBody(skin, pose, Eigen::VectorXd(), ws, kSkinPoseJacobian);
  const Eigen::Vector3d dirs[] = {Eigen::Vector3d(0.3, -0.5, 0.81).normalized(), Eigen::Vector3d::UnitX(),
                                  Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
  const double h = 1e-6;
  for (int i : {0, 1234, 4321, skin.vertexCount - 1}) {
    for (const Eigen::Vector3d& a : dirs) {  // a point-to-plane normal, and the behind axes
      const PoseVector row = pointRow(skin, ws, i, a);
      PoseVector numeric;
      for (int c = 0; c < kPoseDofs; ++c) {
        double delta[kPoseDofs] = {};
        BodyPose plus = pose, minus = pose;
        delta[c] = h;
        applyPoseIncrement(delta, plus);
        delta[c] = -h;
        applyPoseIncrement(delta, minus);
        skinBody(skin, plus, Eigen::VectorXd(), probe);
        const double fp = a.dot(probe.vertex(i));
        skinBody(skin, minus, Eigen::VectorXd(), probe);
        numeric[c] = (fp - a.dot(probe.vertex(i))) / (2 * h);
      }
      EXPECT_LT((row - numeric).norm(), 1e-6 * (1 + row.norm())) << "vertex " << i;
    }
  }
}

TEST_F(TrackingTerms, PriorRowsMatchCentralDifferences) {
  const BodyPose pose = somePose();
  const PoseLinearization lin = PoseLinearization::at(pose);
  int k = -1;
  prior().energy(prior().select(pose), &k);
  Eigen::VectorXd r, rp, rm;
  Eigen::MatrixXd J, unused;
  posePriorRows(prior(), lin, k, r, J);
  ASSERT_EQ(J.cols(), kPoseDofs);
  for (int c = 0; c < kPoseDofs; ++c) {
    double delta[kPoseDofs] = {};
    delta[c] = 1e-6;
    posePriorRows(prior(), PoseLinearization::at(lin.apply(delta)), k, rp, unused);
    delta[c] = -1e-6;
    posePriorRows(prior(), PoseLinearization::at(lin.apply(delta)), k, rm, unused);
    EXPECT_LT(((rp - rm) / 2e-6 - J.col(c)).norm(), 1e-5 * (1 + J.col(c).norm())) << c;
  }
  // Outside the prior's joints (the root, the hands, the translation) the rows are zero.
  for (int c : {0, 1, 2, 66, 67, 68, 69, 70, 71, 72, 73, 74}) EXPECT_EQ(J.col(c).norm(), 0.0) << c;
}

/// r = e + row . x over every block (the 24 joint increments and t).
class LinearRow : public ceres::CostFunction {
 public:
  LinearRow(const PoseVector& row, double e, double w) : row_(std::sqrt(w) * row), e_(std::sqrt(w) * e) {
    set_num_residuals(1);
    for (int b = 0; b < 25; ++b) mutable_parameter_block_sizes()->push_back(3);
  }
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    r[0] = e_;
    for (int b = 0; b < 25; ++b)
      for (int c = 0; c < 3; ++c) r[0] += row_[3 * b + c] * x[b][c];
    if (J)
      for (int b = 0; b < 25; ++b)
        if (J[b])
          for (int c = 0; c < 3; ++c) J[b][c] = row_[3 * b + c];
    return true;
  }

 private:
  PoseVector row_;
  double e_;
};

TEST_F(TrackingTerms, NormalEquationsGiveCeressStepOnTheSameProblem) {
  const SkinningModel skin = SkinningModel::prepare(model());
  SkinningWorkspace ws(skin);
  const BodyPose pose = somePose();
  skinBody(skin, pose, Eigen::VectorXd(), ws, kSkinPoseJacobian);
  PoseNormalEquations ne;
  std::array<Eigen::Vector3d, 25> blocks;
  for (auto& b : blocks) b.setZero();
  ceres::Problem problem;
  std::vector<double*> params;
  for (auto& b : blocks) params.push_back(b.data());
  for (int i = 0; i < skin.vertexCount; i += 7) {  // data-like rows along varied normals
    const Eigen::Vector3d a = Eigen::Vector3d(std::sin(i), std::cos(1.3 * i), 0.5).normalized();
    const double e = 0.01 * std::sin(0.37 * i), w = 1.0 + (i % 3);
    ne.addPointRow(skin, ws, i, a, e, w);
    problem.AddResidualBlock(new LinearRow(pointRow(skin, ws, i, a), e, w), nullptr, params);
  }
  for (int i = 3; i < skin.vertexCount; i += 97) {  // behind-like vector rows
    const Eigen::Vector3d e(0.004, -0.002, 0.006);
    ne.addPointVector(skin, ws, i, e, 10.0);
    for (int c = 0; c < 3; ++c) {
      problem.AddResidualBlock(new LinearRow(pointRow(skin, ws, i, Eigen::Vector3d::Unit(c)), e[c], 10.0),
                               nullptr, params);
    }
  }
  const std::vector<int> frozen = {22, 23};
  for (int k : frozen) problem.SetParameterBlockConstant(blocks[k].data());
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  options.max_num_iterations = 10;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  const PoseVector x = ne.solve(0.0, frozen);
  PoseVector xc;
  for (int b = 0; b < 25; ++b) xc.segment<3>(3 * b) = blocks[b];
  EXPECT_LT((x - xc).norm(), 1e-6 * (1 + xc.norm())) << "ours " << x.norm() << " ceres " << xc.norm();
  EXPECT_EQ(x.segment<6>(66).norm(), 0.0);  // the frozen hands
}

TEST_F(TrackingTerms, BehindTermMovesTheBodyBehindAPlane) {
  // Depth: a wall 2.4 m from the camera, i.e. the plane z = 0.1 of the world, through which
  // the front of a body standing at the origin pokes; Eq. 2 alone (data and prior off)
  // pulls it behind.
  const Eigen::Matrix4d T = test::frontCamera(2.5, 1.0);
  const cv::Mat depth(480, 640, CV_32FC1, cv::Scalar(2.4f));
  const DepthObservation obs = makeDepthObservation(depth, cv::Mat(), test::kinectCamera(), T, DepthParams{});
  BodyTrackParams p;
  p.lambdaData = 0.0;
  p.lambdaPrior = 0.0;
  p.behindSigmaM = 0.01;
  p.behindMaxM = 1.0;  // Eq. 2 as written: every vertex in front, however far
  BodyTracker tracker(model(), Eigen::VectorXd(), nullptr, p, test::kinectCamera());
  const BodyPose start = aPose(45.0);
  const BodyTrackEnergies before = tracker.evaluate(obs, start);
  EXPECT_GT(before.behindPairs, 100);
  // Every pair's target lies sigma behind the wall (world z = 0.1 - sigma).
  PairGates g;
  g.behindSigmaM = 0.01;
  g.behindMaxM = 1.0;
  g.minNormalCos = p.dataMinNormalCos;
  const std::vector<BehindPair> pairs = findBehindPairs(obs, tracker.workspace().vertices, tracker.vertexNormals(), g);
  EXPECT_EQ(static_cast<int>(pairs.size()), before.behindPairs);
  for (const BehindPair& b : pairs) EXPECT_NEAR(b.target.z(), 0.1 - 0.01, 1e-4);
  // The cap: a vertex more than behindMaxM in front of the wall is a part misplaced over
  // another, not paired (exactly those with 0.1 + margin < z <= 0.1 + cap whose normal
  // faces the wall's remain).
  g.behindMaxM = 0.04;
  const std::vector<BehindPair> capped = findBehindPairs(obs, tracker.workspace().vertices, tracker.vertexNormals(), g);
  int within = 0;
  for (int i = 0; i < tracker.skinning().vertexCount; ++i) {
    const double z = tracker.workspace().vertex(i).z();
    const double nz = tracker.vertexNormals()[3 * i + 2];  // the wall's normal is +z
    within += z > 0.1 + g.behindMarginM && z <= 0.1 + g.behindMaxM && nz >= g.minNormalCos;
  }
  EXPECT_GT(within, 10);
  EXPECT_LT(capped.size(), pairs.size());
  EXPECT_NEAR(static_cast<double>(capped.size()), within, 0.02 * within + 2);
  for (const BehindPair& b : capped) {
    EXPECT_LE(tracker.workspace().vertex(b.vertex).z(), 0.1 + g.behindMaxM + 1e-4);
  }
  const BodyTrackResult r = tracker.track(obs, start);
  EXPECT_EQ(r.energies.behindPairs, 0) << "still in front of the wall";
  int front = 0;
  for (int i = 0; i < tracker.skinning().vertexCount; ++i) front += tracker.workspace().vertex(i).z() > 0.1 + g.behindMarginM;
  EXPECT_EQ(front, 0);
  EXPECT_LT(r.pose.translation.z(), -0.02);  // moved back, away from the camera
}

TEST_F(TrackingTerms, DataPairsSkipVerticesHiddenBehindTheDepth) {
  // Depth: a wall 2.4 m from the camera (world z = 0.1) through the front of a body at the
  // origin. A vertex more than data_occluded_m behind the wall is hidden by it (the body
  // under thicker clothes), not paired; those in front of it or less behind still are.
  const Eigen::Matrix4d T = test::frontCamera(2.5, 1.0);
  const cv::Mat depth(480, 640, CV_32FC1, cv::Scalar(2.4f));
  const DepthObservation obs = makeDepthObservation(depth, cv::Mat(), test::kinectCamera(), T, DepthParams{});
  BodyTrackParams p;
  p.depthToModelStep = 0;  // the projective pairs alone
  p.dataMaxDistanceM = 1.0;
  p.dataOccludedM = 1.0;
  BodyTracker wide(model(), Eigen::VectorXd(), nullptr, p, test::kinectCamera());
  wide.evaluate(obs, aPose(45.0));
  p.dataOccludedM = 0.05;
  BodyTracker gated(model(), Eigen::VectorXd(), nullptr, p, test::kinectCamera());
  gated.evaluate(obs, aPose(45.0));
  int expected = 0;
  for (const DataPair& d : wide.dataPairs()) {
    expected += d.normal.dot(wide.workspace().vertex(d.vertex) - d.point) >= -0.05;
  }
  EXPECT_GT(expected, 100);
  EXPECT_LT(expected, static_cast<int>(wide.dataPairs().size()) - 100);
  EXPECT_EQ(static_cast<int>(gated.dataPairs().size()), expected);
  for (const DataPair& d : gated.dataPairs()) {
    EXPECT_GE(gated.workspace().vertex(d.vertex).z(), 0.1 - 0.05 - 1e-4);
  }
}

TEST_F(TrackingTerms, ExplainedShareDropsWhenTheBodyIsOffTheDepth) {
  const Eigen::Matrix4d T = test::frontCamera();
  const BodyPose truth = aPose(45.0);
  const cv::Mat depth = test::renderBodyDepth(model(), truth, Eigen::VectorXd(), T, false);
  const DepthObservation obs = makeDepthObservation(depth, cv::Mat(), test::kinectCamera(), T, DepthParams{});
  BodyTracker tracker(model(), Eigen::VectorXd(), nullptr, BodyTrackParams{}, test::kinectCamera());
  EXPECT_GT(tracker.evaluate(obs, truth).explainedShare, 0.97);
  BodyPose off = truth;
  off.translation.x() += 0.10;  // 10 cm aside: only the overlap is explained
  const double share = tracker.evaluate(obs, off).explainedShare;
  EXPECT_LT(share, 0.7);
  EXPECT_GT(share, 0.05);
  BodyTrackParams p;
  p.depthToModelStep = 0;  // no depth-to-model pairs: the share is not measured
  BodyTracker none(model(), Eigen::VectorXd(), nullptr, p, test::kinectCamera());
  EXPECT_EQ(none.evaluate(obs, off).explainedShare, 1.0);
}

TEST_F(TrackingTerms, JointsTheDepthDoesNotSeeKeepTheirAngles) {
  // The depth of the body without its left arm (faces of vertices skinned mostly to the
  // left shoulder, elbow, wrist and hand dropped): the arm's joints get no pairs. With
  // min_observed_pairs they keep the start's angles exactly; without, the prior moves them.
  const std::vector<int> arm = {16, 18, 20, 22};
  BodyModel armless = model();
  auto dominant = [&](int v) {
    int best = 0;
    for (int j = 1; j < kMaxInfluences; ++j) {
      if (model().skinWeights[v][j] > model().skinWeights[v][best]) best = j;
    }
    return model().skinJoints[v][best];
  };
  armless.faces.clear();
  for (const Vec3i& f : model().faces) {
    bool onArm = false;
    for (int c = 0; c < 3; ++c) onArm |= std::find(arm.begin(), arm.end(), dominant(f[c])) != arm.end();
    if (!onArm) armless.faces.push_back(f);
  }
  ASSERT_LT(armless.faces.size(), model().faces.size() - 500);
  const Eigen::Matrix4d T = test::frontCamera();
  const BodyPose truth = aPose(45.0);
  const cv::Mat depth = test::renderBodyDepth(armless, truth, Eigen::VectorXd(), T, false);
  const DepthObservation obs = makeDepthObservation(depth, cv::Mat(), test::kinectCamera(), T, DepthParams{});
  BodyPose start = truth;
  start.rotations[18] += Eigen::Vector3d(0, 0.35, 0);  // the left elbow 20 degrees off
  BodyTrackParams p;
  BodyTracker held(model(), Eigen::VectorXd(), &prior(), p, test::kinectCamera());
  const BodyPose a = held.track(obs, start).pose;
  for (int k : {16, 18, 20}) EXPECT_EQ(a.rotations[k], start.rotations[k]) << "joint " << k;
  EXPECT_NE(a.rotations[3], start.rotations[3]);  // a seen joint (the spine) still moves
  p.minObservedPairs = 0;
  BodyTracker free(model(), Eigen::VectorXd(), &prior(), p, test::kinectCamera());
  const BodyPose b = free.track(obs, start).pose;
  EXPECT_GT((b.rotations[18] - start.rotations[18]).norm(), 1e-3);
}

TEST_F(TrackingTerms, PairSearchesDoNotDependOnTheThreadCount) {
  const Eigen::Matrix4d T = test::frontCamera();
  const BodyPose truth = aPose(45.0);
  const cv::Mat depth = test::renderBodyDepth(model(), truth, Eigen::VectorXd(), T, true, 5);
  const DepthObservation obs = makeDepthObservation(depth, cv::Mat(), test::kinectCamera(), T, DepthParams{});
  BodyTracker tracker(model(), Eigen::VectorXd(), nullptr, BodyTrackParams{}, test::kinectCamera());
  BodyPose start = truth;
  start.translation.x() += 0.03;
  tracker.evaluate(obs, start);
  const std::vector<double>& v = tracker.workspace().vertices;
  const std::vector<double>& n = tracker.vertexNormals();
  auto search = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    return std::make_pair(findDepthToModelPairs(obs, v, n, PairGates{}, 2), findBehindPairs(obs, v, n, PairGates{}));
  };
  const auto one = search(1), two = search(2);
  ASSERT_GT(one.first.size(), 1000u);
  ASSERT_EQ(one.first.size(), two.first.size());
  for (std::size_t i = 0; i < one.first.size(); ++i) {
    EXPECT_EQ(one.first[i].vertex, two.first[i].vertex);
    EXPECT_EQ(one.first[i].point, two.first[i].point);
  }
  ASSERT_EQ(one.second.size(), two.second.size());
  for (std::size_t i = 0; i < one.second.size(); ++i) EXPECT_EQ(one.second[i].target, two.second[i].target);
}

TEST_F(TrackingTerms, BlockedAssemblyEqualsTheRowByRowSum) {
  const SkinningModel skin = SkinningModel::prepare(model());
  SkinningWorkspace ws(skin);
  skinBody(skin, somePose(), Eigen::VectorXd(), ws, kSkinPoseJacobian);
  const ChainGroups groups = ChainGroups::of(skin);
  ASSERT_GT(groups.columns.size(), 10u);
  std::vector<PointRow> rows;
  PoseNormalEquations byRow, blocked;
  for (int i = 0; i < skin.vertexCount; i += 3) {  // rows of many chains, some points twice
    const Eigen::Vector3d a = Eigen::Vector3d(std::sin(i), std::cos(1.3 * i), 0.5).normalized();
    const double e = 0.01 * std::sin(0.37 * i), w = 0.5 + (i % 5);
    rows.push_back({i, a, e, w});
    byRow.addPointRow(skin, ws, i, a, e, w);
    if (i % 9 == 0) {
      rows.push_back({i, Eigen::Vector3d::UnitY(), -e, 10.0});
      byRow.addPointRow(skin, ws, i, Eigen::Vector3d::UnitY(), -e, 10.0);
    }
  }
  blocked.addPointRows(skin, ws, groups, rows);
  const double scale = byRow.H.cwiseAbs().maxCoeff();
  EXPECT_LT((blocked.H - byRow.H).cwiseAbs().maxCoeff(), 1e-12 * scale);
  EXPECT_LT((blocked.g - byRow.g).cwiseAbs().maxCoeff(), 1e-12 * byRow.g.cwiseAbs().maxCoeff());
  // The lower part stays zero: solve() reads the upper one.
  EXPECT_EQ(PoseMatrix(blocked.H.triangularView<Eigen::StrictlyLower>()).cwiseAbs().maxCoeff(), 0.0);
}

TEST_F(TrackingTerms, DepthToModelPairsAreTheNearestVertexPassingTheGates) {
  const Eigen::Matrix4d T = test::frontCamera();
  const BodyPose truth = aPose(45.0);
  const cv::Mat depth = test::renderBodyDepth(model(), truth, Eigen::VectorXd(), T, true, 5);
  const DepthObservation obs = makeDepthObservation(depth, cv::Mat(), test::kinectCamera(), T, DepthParams{});
  BodyTracker tracker(model(), Eigen::VectorXd(), nullptr, BodyTrackParams{}, test::kinectCamera());
  BodyPose start = truth;
  start.translation += Eigen::Vector3d(0.03, -0.02, 0.04);  // off by 5.4 cm: rings beyond the first
  start.rotations[16] += Eigen::Vector3d(0.0, 0.0, 0.4);
  tracker.evaluate(obs, start);
  const std::vector<double>& v = tracker.workspace().vertices;
  const std::vector<double>& n = tracker.vertexNormals();
  const PairGates gates;
  const int step = 4;
  const std::vector<DataPair> pairs = findDepthToModelPairs(obs, v, n, gates, step);
  // Brute force over every front-facing vertex, the same image order.
  const Eigen::Vector3d eye = obs.cameraCentre();
  std::vector<DataPair> expected;
  for (int pv = 0; pv < obs.camera.height; pv += step)
    for (int pu = 0; pu < obs.camera.width; pu += step) {
      const std::size_t px = static_cast<std::size_t>(pv) * obs.camera.width + pu;
      if (!obs.valid(px)) continue;
      const Eigen::Vector3d u = obs.points[px].cast<double>(), nu = obs.normals[px].cast<double>();
      int best = -1;
      double bestD = gates.maxDistanceM * gates.maxDistanceM;
      for (int i = 0; i < tracker.skinning().vertexCount; ++i) {
        const Eigen::Vector3d vi(v[3 * i], v[3 * i + 1], v[3 * i + 2]), ni(n[3 * i], n[3 * i + 1], n[3 * i + 2]);
        if (!(ni.dot(eye - vi) > 0) || ni.dot(nu) < gates.minNormalCos) continue;
        const double d = (vi - u).squaredNorm();
        if (d < bestD) best = i, bestD = d;
      }
      if (best >= 0) expected.push_back({best, u, nu});
    }
  ASSERT_GT(expected.size(), 500u);
  ASSERT_EQ(pairs.size(), expected.size());
  int differ = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    EXPECT_EQ(pairs[k].point, expected[k].point);
    // The same vertex, or one exactly as near (a tie the grid breaks in its own order).
    if (pairs[k].vertex != expected[k].vertex) {
      ++differ;
      const auto at = [&](int i) { return Eigen::Vector3d(v[3 * i], v[3 * i + 1], v[3 * i + 2]); };
      EXPECT_EQ((at(pairs[k].vertex) - pairs[k].point).squaredNorm(),
                (at(expected[k].vertex) - expected[k].point).squaredNorm());
    }
  }
  EXPECT_LE(differ, 2);
}

}  // namespace
}  // namespace simulcap
