// Skinning.h against Kinematics.h (the reference FK) and central finite differences, on a
// small procedural body: vertices around a plausible T-pose skeleton, 1-4 influences per
// vertex, 3 shape directions, joints regressed as vertex averages.

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>
#include <tbb/task_scheduler_observer.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <random>
#include <thread>

#include "body/BodyModelIO.h"
#include "body/Kinematics.h"
#include "body/Skinning.h"

namespace simulcap {
namespace {

/// A T-pose skeleton (SMPL frame: y up, x to the body's left, z forward), metres.
JointPositions tPoseJoints() {
  JointPositions j;
  const double xs[kJointCount][3] = {
      {0, 0.95, 0},         {0.09, 0.87, 0},     {-0.09, 0.87, 0},   {0, 1.05, -0.01},
      {0.10, 0.50, 0.01},   {-0.10, 0.50, 0.01}, {0, 1.18, 0},       {0.10, 0.10, -0.02},
      {-0.10, 0.10, -0.02}, {0, 1.25, 0.01},     {0.11, 0.03, 0.10}, {-0.11, 0.03, 0.10},
      {0, 1.48, 0},         {0.08, 1.40, 0},     {-0.08, 1.40, 0},   {0, 1.60, 0.02},
      {0.18, 1.42, 0},      {-0.18, 1.42, 0},    {0.45, 1.42, 0},    {-0.45, 1.42, 0},
      {0.70, 1.42, 0},      {-0.70, 1.42, 0},    {0.79, 1.42, 0},    {-0.79, 1.42, 0}};
  for (int k = 0; k < kJointCount; ++k) j[k] = Eigen::Vector3d(xs[k][0], xs[k][1], xs[k][2]);
  return j;
}

BodyPart partOfJoint(int k) {
  static const BodyPart parts[kJointCount] = {
      BodyPart::kPelvis,      BodyPart::kLeftThigh,    BodyPart::kRightThigh,
      BodyPart::kTorso,       BodyPart::kLeftShin,     BodyPart::kRightShin,
      BodyPart::kTorso,       BodyPart::kLeftFoot,     BodyPart::kRightFoot,
      BodyPart::kTorso,       BodyPart::kLeftFoot,     BodyPart::kRightFoot,
      BodyPart::kNeck,        BodyPart::kTorso,        BodyPart::kTorso,
      BodyPart::kHead,        BodyPart::kLeftUpperArm, BodyPart::kRightUpperArm,
      BodyPart::kLeftForearm, BodyPart::kRightForearm, BodyPart::kLeftHand,
      BodyPart::kRightHand,   BodyPart::kLeftHand,     BodyPart::kRightHand};
  return parts[k];
}

/// 12 vertices per joint: 4 bound to the joint alone, placed symmetrically so their
/// average (the regressor row) is the joint; 4 shared with the parent; 4 with 3-4
/// influences including arbitrary other joints (exercises the chain masks).
BodyModel syntheticBody() {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> uni(-1.0, 1.0), pos(0.1, 1.0);
  const JointPositions joints = tPoseJoints();
  BodyModel m;
  m.name = "synthetic";
  const double d = 0.03;
  const Eigen::Vector3d offsets[4] = {{d, 0.01, 0}, {-d, -0.01, 0}, {0, 0.02, d}, {0, -0.02, -d}};
  for (int k = 0; k < kJointCount; ++k) {
    const int base = m.vertexCount();
    const int parent = std::max(kJointParents[k], 0);
    for (int v = 0; v < 12; ++v) {
      Eigen::Vector3d x = joints[k];
      std::array<int, kMaxInfluences> sj = {k, 0, 0, 0};
      std::array<float, kMaxInfluences> sw = {1.0f, 0.0f, 0.0f, 0.0f};
      if (v < 4) {
        x += offsets[v];
      } else {
        x += 0.05 * Eigen::Vector3d(uni(rng), uni(rng), uni(rng));
        if (v < 8) {
          sj = {parent, k, 0, 0};
          sw = {0.3f, 0.7f, 0.0f, 0.0f};
        } else {
          double w[4] = {pos(rng), pos(rng), pos(rng), v < 10 ? 0.0 : pos(rng)};
          const double sum = w[0] + w[1] + w[2] + w[3];
          sj = {k, parent, static_cast<int>((k * 7 + v) % kJointCount),
                static_cast<int>((k * 5 + 3 * v) % kJointCount)};
          // Float weights that sum to 1 within float rounding.
          float acc = 0.0f;
          for (int s = 0; s < 3; ++s) acc += sw[s] = static_cast<float>(w[s] / sum);
          sw[3] = v < 10 ? 0.0f : 1.0f - acc;
          if (v < 10) sw[2] += 1.0f - acc;
        }
      }
      m.templateVertices.push_back(x.cast<float>());
      m.skinJoints.push_back(sj);
      m.skinWeights.push_back(sw);
      m.partLabels.push_back(partOfJoint(k));
    }
    for (int v = 0; v < 4; ++v) m.jointRegressor[k].emplace_back(base + v, 0.25f);
    for (int f = 0; f < 10; ++f) m.faces.emplace_back(base + f, base + f + 1, base + f + 2);
  }
  const int n = m.vertexCount();
  m.shapeDirs.resize(3 * n, 3);
  m.shapeNames = {"scale", "width", "bulge"};
  for (int i = 0; i < n; ++i) {
    const Vec3f& x = m.templateVertices[i];
    m.shapeDirs.block<3, 1>(3 * i, 0) = 0.1f * x;
    m.shapeDirs.block<3, 1>(3 * i, 1) = Vec3f(0.2f * x.x(), 0.0f, 0.0f);
    m.shapeDirs.block<3, 1>(3 * i, 2) =
        0.02f *
        Vec3f(std::sin(7.0f * x.y()), std::cos(5.0f * x.x()), std::sin(3.0f * x.z() + x.y()));
  }
  EXPECT_EQ(validateBodyModel(m), "");
  return m;
}

/// Skin weights of vertex @p i renormalised in double, as SkinningModel::prepare does.
std::array<double, kMaxInfluences> weightsOf(const BodyModel& m, int i) {
  std::array<double, kMaxInfluences> w;
  double sum = 0.0;
  for (int s = 0; s < kMaxInfluences; ++s) sum += w[s] = m.skinWeights[i][s];
  for (double& x : w) x /= sum;
  return w;
}

/// Reference LBS through Kinematics.h: v = sum_k w_k G_k [I | -J_k] v_rest.
std::vector<Eigen::Vector3d> referenceSkin(const BodyModel& m, const BodyPose& pose,
                                           const Eigen::VectorXd& beta) {
  const int n = m.vertexCount();
  std::vector<Eigen::Vector3d> rest(n);
  for (int i = 0; i < n; ++i) {
    rest[i] = m.templateVertices[i].cast<double>() +
              m.shapeDirs.middleRows<3>(3 * i).cast<double>() * beta;
  }
  JointPositions J;
  for (int k = 0; k < kJointCount; ++k) {
    J[k].setZero();
    for (const auto& [v, w] : m.jointRegressor[k]) J[k] += double(w) * rest[v];
  }
  const JointTransforms G = forwardKinematics(J, pose);
  std::vector<Eigen::Vector3d> out(n);
  for (int i = 0; i < n; ++i) {
    out[i].setZero();
    const auto w = weightsOf(m, i);
    for (int s = 0; s < kMaxInfluences; ++s) {
      const int k = m.skinJoints[i][s];
      out[i] += w[s] * (G[k] * (rest[i] - J[k]));
    }
  }
  return out;
}

BodyPose randomPose(unsigned seed, double scale = 0.6) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-scale, scale);
  BodyPose pose;
  for (auto& r : pose.rotations) r = Eigen::Vector3d(uni(rng), uni(rng), uni(rng));
  pose.translation = Eigen::Vector3d(0.3, -0.1, 2.0);
  return pose;
}

struct Fixture : ::testing::Test {
  BodyModel body = syntheticBody();
  SkinningModel model = SkinningModel::prepare(body);
  SkinningWorkspace ws{model};
  Eigen::VectorXd beta = Eigen::Vector3d(0.8, -0.5, 1.2);
};

using Skinning = Fixture;

TEST_F(Skinning, RestPoseGivesShapedRestVerticesAndRegressedJoints) {
  skinBody(model, BodyPose(), beta, ws);
  for (int i = 0; i < body.vertexCount(); ++i) {
    const Eigen::Vector3d expected = body.templateVertices[i].cast<double>() +
                                     body.shapeDirs.middleRows<3>(3 * i).cast<double>() * beta;
    EXPECT_LT((ws.vertex(i) - expected).norm(), 1e-12) << i;
  }
  // Joint k is the average of its 4 symmetric single-influence vertices: at beta = 0 the
  // skeleton itself.
  skinBody(model, BodyPose(), Eigen::VectorXd(), ws);
  const JointPositions skeleton = tPoseJoints();
  for (int k = 0; k < kJointCount; ++k) {
    EXPECT_LT((ws.restJoints[k] - skeleton[k]).norm(), 1e-6) << kJointNames[k];
    EXPECT_LT((ws.jointPositions[k] - skeleton[k]).norm(), 1e-6) << kJointNames[k];
  }
}

TEST_F(Skinning, TranslationMovesEverythingRigidly) {
  BodyPose pose;
  pose.translation = Eigen::Vector3d(0.5, -0.2, 3.0);
  skinBody(model, pose, beta, ws);
  std::vector<double> moved = ws.vertices;
  skinBody(model, BodyPose(), beta, ws);
  for (int i = 0; i < body.vertexCount(); ++i) {
    const Eigen::Vector3d d =
        Eigen::Map<const Eigen::Vector3d>(moved.data() + 3 * i) - ws.vertex(i);
    EXPECT_LT((d - pose.translation).norm(), 1e-12);
  }
}

TEST_F(Skinning, SingleRotatedJointMatchesForwardKinematicsByHand) {
  BodyPose pose;
  pose.rotations[kLeftShoulder] = Eigen::Vector3d(0.0, 0.0, -M_PI / 3);  // arm down 60 deg
  skinBody(model, pose, Eigen::VectorXd(), ws);
  const JointPositions rest = tPoseJoints();
  const JointTransforms G = forwardKinematics(ws.restJoints, pose);
  int movedCount = 0;
  for (int i = 0; i < body.vertexCount(); ++i) {
    Eigen::Vector3d expected = Eigen::Vector3d::Zero();
    const Eigen::Vector3d x = body.templateVertices[i].cast<double>();
    const auto w = weightsOf(body, i);
    for (int s = 0; s < kMaxInfluences; ++s) {
      const int k = body.skinJoints[i][s];
      expected += w[s] * (G[k] * (x - ws.restJoints[k]));
    }
    EXPECT_LT((ws.vertex(i) - expected).norm(), 1e-12) << i;
    if ((ws.vertex(i) - x).norm() > 1e-9) ++movedCount;
  }
  EXPECT_GT(movedCount, 30);
  // The elbow swings down about the shoulder: the bone keeps its length, points down-out.
  const Eigen::Vector3d bone = ws.jointPositions[kLeftElbow] - ws.jointPositions[kLeftShoulder];
  EXPECT_NEAR(bone.norm(), (rest[kLeftElbow] - rest[kLeftShoulder]).norm(), 1e-6);
  EXPECT_NEAR(bone.normalized().dot(Eigen::Vector3d(0.5, -std::sqrt(3.0) / 2, 0)), 1.0, 1e-9);
  // A vertex bound only to the right wrist does not move.
  const int rightWrist = 12 * kRightWrist;
  EXPECT_LT((ws.vertex(rightWrist) - body.templateVertices[rightWrist].cast<double>()).norm(),
            1e-12);
}

TEST_F(Skinning, ArbitraryPoseAndShapeMatchReference) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const BodyPose pose = randomPose(seed, 1.5);
    skinBody(model, pose, beta, ws, kSkinAllJacobians);
    const auto ref = referenceSkin(body, pose, beta);
    for (int i = 0; i < body.vertexCount(); ++i) EXPECT_LT((ws.vertex(i) - ref[i]).norm(), 1e-12);
  }
}

/// Max-abs error of @p analytic against @p numeric, relative to the column's magnitude.
double relativeError(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric) {
  return (analytic - numeric).cwiseAbs().maxCoeff() / std::max(numeric.cwiseAbs().maxCoeff(), 1e-3);
}

/// Dense 3n x (75 + S) Jacobian of the last skinBody call.
Eigen::MatrixXd stackedJacobian(const SkinningModel& model, const SkinningWorkspace& ws) {
  const int cols = 3 * kJointCount + 3 + model.shapeCount;
  Eigen::MatrixXd J(3 * model.vertexCount, cols);
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> block(3, cols);
  for (int i = 0; i < model.vertexCount; ++i) {
    denseVertexJacobian(model, ws, i, block);
    J.middleRows<3>(3 * i) = block;
  }
  return J;
}

Eigen::VectorXd positions(const SkinningWorkspace& ws) {
  return Eigen::Map<const Eigen::VectorXd>(ws.vertices.data(), ws.vertices.size());
}

TEST_F(Skinning, PoseAndTranslationJacobiansMatchCentralDifferences) {
  const BodyPose pose = randomPose(7);
  skinBody(model, pose, beta, ws, kSkinAllJacobians);
  const Eigen::MatrixXd J = stackedJacobian(model, ws);
  const double h = 1e-6;
  SkinningWorkspace tmp(model);
  double worst = 0.0;
  for (int col = 0; col < 3 * kJointCount + 3; ++col) {
    double delta[75] = {};
    BodyPose plus = pose, minus = pose;
    delta[col] = h;
    applyPoseIncrement(delta, plus);
    delta[col] = -h;
    applyPoseIncrement(delta, minus);
    skinBody(model, plus, beta, tmp);
    const Eigen::VectorXd vp = positions(tmp);
    skinBody(model, minus, beta, tmp);
    const Eigen::VectorXd fd = (vp - positions(tmp)) / (2 * h);
    const double err = relativeError(J.col(col), fd);
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-5) << "column " << col;
  }
  char text[32];
  std::snprintf(text, sizeof(text), "%.3g", worst);
  RecordProperty("worst_relative_error", text);
}

TEST_F(Skinning, ShapeJacobianMatchesCentralDifferences) {
  const BodyPose pose = randomPose(8);
  skinBody(model, pose, beta, ws, kSkinAllJacobians);
  const Eigen::MatrixXd J = stackedJacobian(model, ws);
  SkinningWorkspace tmp(model);
  const double h = 1e-5;
  for (int c = 0; c < model.shapeCount; ++c) {
    Eigen::VectorXd bp = beta, bm = beta;
    bp[c] += h;
    bm[c] -= h;
    skinBody(model, pose, bp, tmp);
    const Eigen::VectorXd vp = positions(tmp);
    skinBody(model, pose, bm, tmp);
    const Eigen::VectorXd fd = (vp - positions(tmp)) / (2 * h);
    EXPECT_LT(relativeError(J.col(3 * kJointCount + 3 + c), fd), 1e-5) << body.shapeNames[c];
    EXPECT_GT(fd.norm(), 1e-3);
  }
}

TEST_F(Skinning, PoseIncrementsDependOnlyOnThePose) {
  // The world rotations come from the pose itself: what skinBody computes for it, bit for
  // bit, and a step applied to pose A gives the same pose whatever the workspace skinned
  // last (a solver's trial step skins other poses in between).
  const BodyPose a = randomPose(11, 1.2), b = randomPose(12, 1.2);
  skinBody(model, a, beta, ws);
  const auto Qa = ws.jointRotations;
  const auto Q = jointWorldRotations(a);
  for (int k = 0; k < kJointCount; ++k) EXPECT_EQ(Q[k], Qa[k]) << k;
  for (int k : {int(kPelvis), int(kLeftKnee), int(kSpine3), int(kRightWrist), int(kHead)}) {
    const int p = kJointParents[k];
    const Eigen::Matrix3d expected = p < 0 ? so3LeftJacobian(a.rotations[k])
                                           : Eigen::Matrix3d(Qa[p] * so3LeftJacobian(a.rotations[k]));
    EXPECT_EQ(rotationIncrementPerAxisAngle(a, k), expected) << k;
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-0.05, 0.05);
  double delta[75];
  for (double& d : delta) d = uni(rng);
  BodyPose first = a, second = a;
  applyPoseIncrement(delta, first);
  skinBody(model, b, beta, ws);  // another pose in between
  applyPoseIncrement(delta, second);
  EXPECT_EQ(first.toVector(), second.toVector());
  // ...and it is the step linearised at a: theta_k <- log(Rot(Q_p(a)^T delta_k) Rot(theta_k)).
  const int k = kLeftElbow, p = kJointParents[k];
  const Eigen::Vector3d dk(delta[3 * k], delta[3 * k + 1], delta[3 * k + 2]);
  const Eigen::Matrix3d expected =
      axisAngleToMatrix(Eigen::Vector3d(Qa[p].transpose() * dk)) * axisAngleToMatrix(a.rotations[k]);
  EXPECT_LT((axisAngleToMatrix(first.rotations[k]) - expected).norm(), 1e-12);
  EXPECT_GT((first.toVector() - a.toVector()).norm(), 1e-3);
}

TEST_F(Skinning, AxisAngleChainRuleMatchesCentralDifferencesOfTheReference) {
  const BodyPose pose = randomPose(9, 1.0);
  skinBody(model, pose, beta, ws, kSkinAllJacobians);
  const Eigen::MatrixXd J = stackedJacobian(model, ws);
  const double h = 1e-6;
  for (int k : {int(kPelvis), int(kSpine3), int(kLeftElbow), int(kRightKnee), int(kHead)}) {
    const Eigen::MatrixXd analytic =
        J.middleCols<3>(3 * k) * rotationIncrementPerAxisAngle(pose, k);
    for (int a = 0; a < 3; ++a) {
      BodyPose plus = pose, minus = pose;
      plus.rotations[k][a] += h;
      minus.rotations[k][a] -= h;
      const auto rp = referenceSkin(body, plus, beta), rm = referenceSkin(body, minus, beta);
      Eigen::VectorXd fd(3 * body.vertexCount());
      for (int i = 0; i < body.vertexCount(); ++i) fd.segment<3>(3 * i) = (rp[i] - rm[i]) / (2 * h);
      EXPECT_LT(relativeError(analytic.col(a), fd), 1e-5) << kJointNames[k] << " axis " << a;
    }
  }
}

TEST_F(Skinning, ChainsHoldExactlyTheJointsThatMoveAVertex) {
  // A vertex bound only to the left hand depends on its 9 ancestors-or-self.
  const int hand = 12 * kLeftHand;
  ASSERT_EQ(model.chainLength(hand), 9);
  const int expected[9] = {kPelvis,       kSpine1,    kSpine2,    kSpine3,  kLeftCollar,
                           kLeftShoulder, kLeftElbow, kLeftWrist, kLeftHand};
  for (int c = 0; c < 9; ++c)
    EXPECT_EQ(model.chainJoints[model.chainOffsets[hand] + c], expected[c]);
  // Joints outside a vertex's chain have a zero finite difference (checked for all vertices
  // in PoseAndTranslationJacobiansMatchCentralDifferences, since the dense blocks are zero there).
  for (int i = 0; i < model.vertexCount; ++i) {
    EXPECT_GE(model.chainLength(i), 1);
    EXPECT_EQ(model.chainJoints[model.chainOffsets[i]], kPelvis);
  }
}

TEST_F(Skinning, ApplyingAStepMovesVerticesToSecondOrder) {
  const BodyPose pose = randomPose(10);
  skinBody(model, pose, beta, ws, kSkinAllJacobians);
  const Eigen::MatrixXd J = stackedJacobian(model, ws).leftCols(75);
  const Eigen::VectorXd v0 = positions(ws);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Eigen::Matrix<double, 75, 1> dir;
  for (int c = 0; c < 75; ++c) dir[c] = uni(rng);
  double previous = 0.0;
  for (double step : {1e-2, 1e-3}) {
    const Eigen::Matrix<double, 75, 1> delta = step * dir;
    BodyPose moved = pose;
    applyPoseIncrement(delta.data(), moved);
    SkinningWorkspace tmp(model);
    skinBody(model, moved, beta, tmp);
    const double residual = (positions(tmp) - v0 - J * delta).cwiseAbs().maxCoeff();
    if (previous > 0.0) {
      EXPECT_LT(residual, previous / 50.0);  // O(step^2)
    }
    previous = residual;
  }
}

TEST_F(Skinning, WorkspaceIsReusedWithoutReallocation) {
  skinBody(model, randomPose(1), beta, ws, kSkinAllJacobians);
  const double* v = ws.vertices.data();
  const double* l = ws.rotationLevers.data();
  const double* s = ws.shapeJacobian.data();
  for (unsigned seed = 2; seed < 6; ++seed) {
    skinBody(model, randomPose(seed), beta * double(seed), ws, kSkinAllJacobians);
    skinBody(model, randomPose(seed), Eigen::VectorXd(), ws, kSkinVertices);
  }
  EXPECT_EQ(ws.vertices.data(), v);
  EXPECT_EQ(ws.rotationLevers.data(), l);
  EXPECT_EQ(ws.shapeJacobian.data(), s);
  EXPECT_EQ(ws.computed, kSkinVertices);
  EXPECT_THROW(skinBody(model, BodyPose(), Eigen::VectorXd::Zero(2), ws), std::invalid_argument);
}

/// 24 x 12 x 20 = 5760 vertices: above the parallel threshold.
BodyModel bigSyntheticBody() {
  BodyModel small = syntheticBody();
  BodyModel big = small;
  big.templateVertices.clear(), big.skinJoints.clear(), big.skinWeights.clear(),
      big.partLabels.clear();
  const int copies = 20, n = small.vertexCount();
  big.shapeDirs.resize(3 * n * copies, small.shapeCount());
  for (int c = 0; c < copies; ++c) {
    for (int i = 0; i < n; ++i) {
      big.templateVertices.push_back(small.templateVertices[i] + Vec3f(0, 0, 0.001f * c));
      big.skinJoints.push_back(small.skinJoints[i]);
      big.skinWeights.push_back(small.skinWeights[i]);
      big.partLabels.push_back(small.partLabels[i]);
    }
    big.shapeDirs.middleRows(3 * n * c, 3 * n) = small.shapeDirs;
  }
  return big;
}

TEST(SkinningThreads, ResultsDoNotDependOnTheThreadCount) {
  const SkinningModel model = SkinningModel::prepare(bigSyntheticBody());
  const Eigen::VectorXd beta = Eigen::Vector3d(0.3, 0.2, -0.4);
  SkinningWorkspace one(model), many(model);
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    skinBody(model, randomPose(4), beta, one, kSkinAllJacobians);
  }
  skinBody(model, randomPose(4), beta, many, kSkinAllJacobians);
  EXPECT_EQ(one.vertices, many.vertices);
  EXPECT_EQ(one.rotationLevers, many.rotationLevers);
  EXPECT_EQ(one.shapeJacobian, many.shapeJacobian);
}

/// Counts the TBB worker threads that join @p arena (on_scheduler_entry with is_worker).
struct ArenaWorkerCounter : tbb::task_scheduler_observer {
  std::atomic<int> workers{0};
  explicit ArenaWorkerCounter(tbb::task_arena& arena) : tbb::task_scheduler_observer(arena) {
    observe(true);
  }
  ~ArenaWorkerCounter() override { observe(false); }
  void on_scheduler_entry(bool isWorker) override {
    if (isWorker) ++workers;
  }
};

TEST(SkinningThreads, SerialWorkspacesMatchParallelAndStayOnTheCallingThread) {
  const SkinningModel model = SkinningModel::prepare(bigSyntheticBody());
  ASSERT_GE(model.vertexCount, 4096);
  const Eigen::VectorXd beta = Eigen::Vector3d(-0.2, 0.5, 0.7);
  SkinningWorkspace parallel(model), serial(model);
  serial.parallel = false;
  EXPECT_TRUE(parallel.parallel);  // the default
  serial.resize(model);
  EXPECT_FALSE(serial.parallel);  // a policy: resize keeps it
  skinBody(model, randomPose(21), beta, parallel, kSkinAllJacobians);
  skinBody(model, randomPose(21), beta, serial, kSkinAllJacobians);
  EXPECT_EQ(serial.vertices, parallel.vertices);
  EXPECT_EQ(serial.rotationLevers, parallel.rotationLevers);
  EXPECT_EQ(serial.shapeJacobian, parallel.shapeJacobian);

  // Run inside an explicit arena: a parallel_for there would be offered to its workers; the
  // serial call spawns no task, so no worker ever joins (this cannot fail spuriously: TBB
  // sends workers only to an arena with work). Whether workers join the parallel calls is
  // up to the scheduler, so that count is only recorded.
  tbb::task_arena arena;  // the default concurrency (a larger one would warn on few cores)
  ArenaWorkerCounter counter(arena);
  arena.execute([&] {
    for (unsigned seed = 22; seed < 26; ++seed) {
      skinBody(model, randomPose(seed), beta * double(seed - 21), serial, kSkinAllJacobians);
    }
  });
  EXPECT_EQ(counter.workers.load(), 0);
  arena.execute([&] {
    for (unsigned seed = 22; seed < 26; ++seed) {
      skinBody(model, randomPose(seed), beta, parallel, kSkinAllJacobians);
    }
  });
  RecordProperty("workers_joining_parallel_calls", counter.workers.load());

  // Two threads at once, each with its own serial workspace and pose, as a solver's
  // threads would: each equals the single-threaded result.
  const BodyPose poses[2] = {randomPose(31, 1.0), randomPose(32, 1.0)};
  SkinningWorkspace expected[2] = {SkinningWorkspace(model), SkinningWorkspace(model)};
  SkinningWorkspace got[2] = {SkinningWorkspace(model), SkinningWorkspace(model)};
  for (int t = 0; t < 2; ++t) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    skinBody(model, poses[t], beta, expected[t], kSkinAllJacobians);
    got[t].parallel = false;
  }
  std::thread threads[2];
  for (int t = 0; t < 2; ++t) {
    threads[t] = std::thread([&, t] {
      for (int repeat = 0; repeat < 3; ++repeat) {
        skinBody(model, poses[t], repeat == 1 ? Eigen::VectorXd(beta * 2.0) : beta, got[t],
                 kSkinAllJacobians);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (int t = 0; t < 2; ++t) {
    EXPECT_EQ(got[t].vertices, expected[t].vertices) << "thread " << t;
    EXPECT_EQ(got[t].rotationLevers, expected[t].rotationLevers) << "thread " << t;
    EXPECT_EQ(got[t].shapeJacobian, expected[t].shapeJacobian) << "thread " << t;
  }
  EXPECT_NE(got[0].vertices, got[1].vertices);
}

TEST(So3, LeftJacobianMatchesDifferencesOfRodrigues) {
  for (const Eigen::Vector3d& w :
       {Eigen::Vector3d(0.3, -1.1, 0.5), Eigen::Vector3d(1e-6, 0, 2e-6)}) {
    const Eigen::Matrix3d Jl = so3LeftJacobian(w);
    const double h = 1e-6;
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[a] = h;
      const Eigen::Matrix3d dR = (axisAngleToMatrix(w + e) - axisAngleToMatrix(w - e)) / (2 * h) *
                                 axisAngleToMatrix(w).transpose();
      const Eigen::Vector3d omega(dR(2, 1), dR(0, 2), dR(1, 0));  // vee of a skew matrix
      EXPECT_LT((omega - Jl.col(a)).norm(), 1e-8);
    }
  }
}

}  // namespace
}  // namespace simulcap
