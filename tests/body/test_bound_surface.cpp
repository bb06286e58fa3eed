// BoundSurface.h on the default body (10,646 vertices, 10 shape coefficients; generated
// once, ~1 s): a surface with the body's own rest vertices and weights reproduces skinBody;
// a "garment" 2 cm outside the shaped rest surface with 2-4 influences per vertex has pose,
// translation and shape Jacobians equal to central differences; bad input and unprepared
// workspaces are rejected; results do not depend on the threading policy.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "body/BoundSurface.h"
#include "body/DefaultBody.h"
#include "body/Skinning.h"
#include "mesh/TriMesh.h"

namespace simulcap {
namespace {

using RowJacobian = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>;

struct DefaultBodyData {
  BodyModel body = makeDefaultBody();
  SkinningModel model = SkinningModel::prepare(body);
};

const DefaultBodyData& defaultBody() {
  static const DefaultBodyData data;
  return data;
}

/// A pose with every joint bent by up to @p amplitude radians per axis, off the origin.
BodyPose bentPose(unsigned seed, double amplitude) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(-amplitude, amplitude);
  Eigen::Matrix<double, 75, 1> v;
  for (int c = 0; c < 72; ++c) v[c] = angle(rng);
  v.tail<3>() = Eigen::Vector3d(-0.2, 0.1, 2.5);
  return BodyPose::fromVector(v);
}

/// Shape coefficients in [-1.5, 1.5] sd.
Eigen::VectorXd someShape(unsigned seed, int count) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> sd(-1.5, 1.5);
  Eigen::VectorXd beta(count);
  for (int c = 0; c < count; ++c) beta[c] = sd(rng);
  return beta;
}

/// The body's own influences (float weights widened exactly to double).
void bodyInfluences(const BodyModel& body, std::vector<std::uint8_t>& joints,
                    std::vector<double>& weights) {
  joints.clear(), weights.clear();
  for (int i = 0; i < body.vertexCount(); ++i) {
    for (int s = 0; s < kMaxInfluences; ++s) {
      joints.push_back(static_cast<std::uint8_t>(body.skinJoints[i][s]));
      weights.push_back(body.skinWeights[i][s]);
    }
  }
}

double maxAbsDifference(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) {
    worst = std::max(worst, std::abs(a[k] - b[k]));
  }
  return worst;
}

TEST(BoundSurface, BodysOwnVerticesAndWeightsReproduceSkinBody) {
  const DefaultBodyData& d = defaultBody();
  const SkinningModel& model = d.model;
  std::vector<std::uint8_t> joints;
  std::vector<double> weights;
  bodyInfluences(d.body, joints, weights);
  SkinningWorkspace ws(model);
  const int S = model.shapeCount;
  for (const Eigen::VectorXd& beta : {Eigen::VectorXd(Eigen::VectorXd::Zero(S)), someShape(3, S)}) {
    shapeBody(model, beta, ws);  // v_rest(beta), held fixed by the surface
    const BoundSurface surface = BoundSurface::prepare(ws.restVertices, joints, weights);
    ASSERT_EQ(surface.vertexCount, model.vertexCount);
    EXPECT_EQ(surface.influenceCount, model.influenceCount);
    EXPECT_EQ(surface.influenceJoints, model.influenceJoints);
    EXPECT_EQ(surface.influenceWeights, model.influenceWeights);
    EXPECT_EQ(surface.chainOffsets, model.chainOffsets);
    EXPECT_EQ(surface.chainJoints, model.chainJoints);
    EXPECT_EQ(surface.chainMasks, model.chainMasks);
    EXPECT_EQ(surface.chainWeights, model.chainWeights);
    BoundSurfaceWorkspace out(surface, S);
    for (unsigned seed : {1u, 2u}) {
      const BodyPose pose = bentPose(seed, 0.5);
      // Vertices and levers: the same kernel on the same numbers, bit for bit.
      skinBody(model, pose, beta, ws, kSkinPoseJacobian);
      poseBoundSurface(model, ws, surface, out, kSkinPoseJacobian);
      EXPECT_EQ(out.vertices, ws.vertices);
      EXPECT_EQ(out.rotationLevers, ws.rotationLevers);
      EXPECT_EQ(out.computed, unsigned(kSkinPoseJacobian));
      // With the shape Jacobian too; the body's has the extra term (sum_s w_s Q_js) S_i of
      // its rest vertices moving with beta, which the bound surface's fixed ones lack.
      skinBody(model, pose, beta, ws, kSkinAllJacobians);
      poseBoundSurface(model, ws, surface, out, kSkinAllJacobians);
      EXPECT_LT(maxAbsDifference(out.vertices, ws.vertices), 1e-12);
      EXPECT_LT(maxAbsDifference(out.rotationLevers, ws.rotationLevers), 1e-12);
      double worst = 0.0;
      for (int i = 0; i < model.vertexCount; ++i) {
        Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
        for (int s = 0; s < model.influenceCount[i]; ++s) {
          M += model.influenceWeights[4 * i + s] *
               ws.jointRotations[model.influenceJoints[4 * i + s]];
        }
        const Eigen::Map<const RowJacobian> Si(model.shapeDirs.data() + 3 * S * i, 3, S);
        const RowJacobian restTerm = M * Si;
        worst = std::max(worst, (ws.vertexShapeJacobian(i) - out.vertexShapeJacobian(i) - restTerm)
                                    .cwiseAbs()
                                    .maxCoeff());
      }
      EXPECT_LT(worst, 1e-12);
    }
  }
}

/// A garment 2 cm outside the rest surface at @p beta (along the area-weighted normals),
/// with the body's influences of the vertex plus, in every empty slot, another joint
/// (anywhere in the tree: chains with partial masks) with a random weight.
BoundSurface garmentAround(const BodyModel& body, const SkinningWorkspace& shaped,
                           unsigned seed) {
  TriMesh rest;
  rest.faces = body.faces;
  for (int i = 0; i < body.vertexCount(); ++i) {
    rest.vertices.push_back(Eigen::Map<const Eigen::Vector3d>(shaped.restVertices.data() + 3 * i)
                                .cast<float>());
  }
  computeVertexNormals(rest);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> anyJoint(0, kJointCount - 1);
  std::uniform_real_distribution<double> extra(0.05, 0.5);
  std::vector<Eigen::Vector3d> x;
  std::vector<std::uint8_t> joints;
  std::vector<double> weights;
  for (int i = 0; i < body.vertexCount(); ++i) {
    x.push_back(rest.vertices[i].cast<double>() + 0.02 * rest.normals[i].cast<double>());
    double w[kMaxInfluences], sum = 0.0;
    for (int s = 0; s < kMaxInfluences; ++s) {
      const bool empty = body.skinWeights[i][s] <= 0.0f;
      joints.push_back(static_cast<std::uint8_t>(empty ? anyJoint(rng) : body.skinJoints[i][s]));
      sum += w[s] = empty ? extra(rng) : body.skinWeights[i][s];
    }
    for (double ws : w) weights.push_back(ws / sum);
  }
  return BoundSurface::prepare(x, joints, weights);
}

/// Central differences (f(+h) - f(-h)) / 2h of @p f(column, step) for each column.
Eigen::MatrixXd centralDifferences(int columns, double h,
                                   const std::function<Eigen::VectorXd(int, double)>& f) {
  Eigen::MatrixXd fd;
  for (int c = 0; c < columns; ++c) {
    const Eigen::VectorXd d = (f(c, h) - f(c, -h)) / (2 * h);
    if (c == 0) fd.resize(d.size(), columns);
    fd.col(c) = d;
  }
  return fd;
}

struct BoundGarment : ::testing::Test {
  const SkinningModel& model = defaultBody().model;
  const int S = model.shapeCount;
  const Eigen::VectorXd beta = someShape(7, S);
  SkinningWorkspace ws{model};
  BoundSurface garment;
  BoundSurfaceWorkspace out;

  void SetUp() override {
    shapeBody(model, beta, ws);
    garment = garmentAround(defaultBody().body, ws, 11);
    out.resize(garment, S);
    scratchOut.resize(garment, S);
  }

  /// Posed garment vertices (3n) at @p pose and @p shape, on scratch workspaces.
  Eigen::VectorXd posedGarment(const BodyPose& pose, const Eigen::VectorXd& shape) {
    skinBody(model, pose, shape, scratch);
    poseBoundSurface(model, scratch, garment, scratchOut);
    return Eigen::Map<const Eigen::VectorXd>(scratchOut.vertices.data(), scratchOut.vertices.size());
  }

  /// The analytic 3n x (75 + S) Jacobian of the last poseBoundSurface call into out.
  Eigen::MatrixXd analyticJacobian() const {
    Eigen::MatrixXd J(3 * garment.vertexCount, 3 * kJointCount + 3 + S);
    RowJacobian block(3, J.cols());
    for (int i = 0; i < garment.vertexCount; ++i) {
      denseBoundVertexJacobian(garment, out, i, block);
      J.middleRows<3>(3 * i) = block;
    }
    return J;
  }

  SkinningWorkspace scratch{model};
  BoundSurfaceWorkspace scratchOut;
};

/// Largest deviation of @p analytic from @p numeric, relative to the largest |numeric|.
double relativeDeviation(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric) {
  const double scale = std::max(numeric.cwiseAbs().maxCoeff(), 1e-3);
  return (analytic - numeric).cwiseAbs().maxCoeff() / scale;
}

TEST_F(BoundGarment, HasSeveralInfluencesAndCrossingChains) {
  int influences = 0, partial = 0;
  for (int i = 0; i < garment.vertexCount; ++i) {
    influences += garment.influenceCount[i];
    const unsigned full = (1u << garment.influenceCount[i]) - 1u;
    for (int e = garment.chainOffsets[i]; e < garment.chainOffsets[i + 1]; ++e) {
      partial += garment.chainMasks[e] != full;
    }
  }
  EXPECT_GT(influences, 3 * garment.vertexCount);  // mostly 4 per vertex
  EXPECT_GT(partial, garment.vertexCount);
  EXPECT_GE(garment.vertexCount, 4096);  // above the parallel threshold
}

TEST_F(BoundGarment, PoseAndTranslationJacobiansMatchCentralDifferences) {
  const BodyPose pose = bentPose(5, 0.6);
  skinBody(model, pose, beta, ws, kSkinAllJacobians);
  poseBoundSurface(model, ws, garment, out, kSkinAllJacobians);
  const Eigen::MatrixXd fd = centralDifferences(75, 1e-6, [&](int c, double step) {
    Eigen::Matrix<double, 75, 1> delta = Eigen::Matrix<double, 75, 1>::Zero();
    delta[c] = step;
    BodyPose moved = pose;
    applyPoseIncrement(delta.data(), moved);
    return posedGarment(moved, beta);
  });
  const Eigen::MatrixXd J = analyticJacobian();
  double worst = 0.0;
  for (int c = 0; c < 75; ++c) {
    const double dev = relativeDeviation(J.col(c), fd.col(c));
    worst = std::max(worst, dev);
    EXPECT_LT(dev, 1e-5) << "column " << c;
  }
  char text[32];
  std::snprintf(text, sizeof(text), "%.3g", worst);
  RecordProperty("worst_relative_deviation", text);
  // Translation moves every vertex rigidly: the block is exactly I.
  EXPECT_LT((fd.middleCols<3>(72) - J.middleCols<3>(72)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST_F(BoundGarment, ShapeJacobianMatchesCentralDifferencesWithFixedRestVertices) {
  const BodyPose pose = bentPose(6, 0.6);
  skinBody(model, pose, beta, ws, kSkinAllJacobians);
  poseBoundSurface(model, ws, garment, out, kSkinAllJacobians);
  const Eigen::MatrixXd fd = centralDifferences(S, 1e-5, [&](int c, double step) {
    Eigen::VectorXd b = beta;
    b[c] += step;
    return posedGarment(pose, b);
  });
  const Eigen::MatrixXd J = analyticJacobian().rightCols(S);
  for (int c = 0; c < S; ++c) {
    EXPECT_LT(relativeDeviation(J.col(c), fd.col(c)), 1e-5) << "shape " << c;
    EXPECT_GT(fd.col(c).norm(), 1e-3) << "shape " << c;  // the joints move with beta
  }
}

TEST_F(BoundGarment, SerialAndParallelWorkspacesAgreeBitForBit) {
  BoundSurfaceWorkspace serial;
  serial.parallel = false;
  serial.resize(garment, S);
  EXPECT_FALSE(serial.parallel);
  EXPECT_TRUE(out.parallel);
  skinBody(model, bentPose(8, 0.8), beta, ws, kSkinAllJacobians);
  poseBoundSurface(model, ws, garment, out, kSkinAllJacobians);
  poseBoundSurface(model, ws, garment, serial, kSkinAllJacobians);
  EXPECT_EQ(serial.vertices, out.vertices);
  EXPECT_EQ(serial.rotationLevers, out.rotationLevers);
  EXPECT_EQ(serial.shapeJacobian, out.shapeJacobian);
}

TEST_F(BoundGarment, NeedsAPosedWorkspaceWithTheRequestedTermsAndReusesItsBuffers) {
  SkinningWorkspace fresh(model);
  EXPECT_THROW(poseBoundSurface(model, fresh, garment, out), std::invalid_argument);
  // Vertices and levers need only the transforms; the shape Jacobian needs C_k.
  skinBody(model, bentPose(9, 0.5), beta, ws, kSkinPoseJacobian);
  EXPECT_NO_THROW(poseBoundSurface(model, ws, garment, out, kSkinPoseJacobian));
  try {
    poseBoundSurface(model, ws, garment, out, kSkinShapeJacobian);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kSkinShapeJacobian"), std::string::npos) << e.what();
  }
  RowJacobian block(3, 75 + S);
  EXPECT_THROW(denseBoundVertexJacobian(garment, out, 0, block), std::invalid_argument);
  BoundSurfaceWorkspace unsized;
  EXPECT_THROW(poseBoundSurface(model, ws, garment, unsized), std::invalid_argument);
  BoundSurfaceWorkspace wrongShapes(garment, S - 1);
  EXPECT_THROW(poseBoundSurface(model, ws, garment, wrongShapes), std::invalid_argument);

  const double* v = out.vertices.data();
  const double* l = out.rotationLevers.data();
  const double* j = out.shapeJacobian.data();
  for (unsigned seed = 10; seed < 13; ++seed) {
    skinBody(model, bentPose(seed, 0.5), beta * 0.5, ws, kSkinAllJacobians);
    poseBoundSurface(model, ws, garment, out, kSkinAllJacobians);
  }
  EXPECT_EQ(out.vertices.data(), v);
  EXPECT_EQ(out.rotationLevers.data(), l);
  EXPECT_EQ(out.shapeJacobian.data(), j);
  EXPECT_EQ(out.computed, unsigned(kSkinAllJacobians));
  EXPECT_NO_THROW(denseBoundVertexJacobian(garment, out, 0, block));
  RowJacobian narrow(3, 75);
  EXPECT_THROW(denseBoundVertexJacobian(garment, out, 0, narrow), std::invalid_argument);
}

/// Expects prepare to throw std::invalid_argument whose message holds @p vertex and
/// @p problem.
void expectRejected(const std::vector<double>& rest, const std::vector<std::uint8_t>& joints,
                    const std::vector<double>& weights, const std::string& vertex,
                    const std::string& problem) {
  try {
    BoundSurface::prepare(rest, joints, weights);
    ADD_FAILURE() << "accepted; expected: " << problem;
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(vertex), std::string::npos) << what;
    EXPECT_NE(what.find(problem), std::string::npos) << what;
  }
}

TEST(BoundSurfacePrepare, RejectsBadInputNamingTheVertex) {
  const int n = 10;
  std::vector<double> rest(3 * n, 0.5);
  std::vector<std::uint8_t> joints(4 * n, 0);
  std::vector<double> weights(4 * n, 0.0);
  for (int i = 0; i < n; ++i) {
    joints[4 * i] = kLeftElbow, joints[4 * i + 1] = kLeftWrist;
    weights[4 * i] = 0.25, weights[4 * i + 1] = 0.75;
  }
  const BoundSurface ok = BoundSurface::prepare(rest, joints, weights);
  EXPECT_EQ(ok.vertexCount, n);
  EXPECT_EQ(ok.influenceCount[7], 2);

  auto bad = [&](auto change, const std::string& problem) {
    std::vector<double> r = rest, w = weights;
    std::vector<std::uint8_t> j = joints;
    change(r, j, w);
    expectRejected(r, j, w, "vertex 7:", problem);
  };
  using R = std::vector<double>&;
  using J = std::vector<std::uint8_t>&;
  bad([](R r, J, R) { r[3 * 7 + 1] = std::nan(""); }, "rest position is not finite");
  bad([](R, J j, R) { j[4 * 7 + 2] = 24; }, "influence joint 24 of 24 (slot 2)");
  bad([](R, J, R w) { w[4 * 7 + 1] = std::numeric_limits<double>::infinity(); },
      "influence weight is not finite (slot 1)");
  bad([](R, J, R w) { w[4 * 7] = -0.25, w[4 * 7 + 2] = 0.5; },
      "negative influence weight -0.25 (slot 0)");
  bad([](R, J, R w) { w[4 * 7 + 1] = 0.65; }, "influence weights sum to 0.9");
  bad([](R, J, R w) { w[4 * 7] = w[4 * 7 + 1] = 0.0; }, "influence weights sum to 0");
  expectRejected(std::vector<double>(3 * n - 1), joints, weights, "", "not a multiple of 3");
  expectRejected(rest, std::vector<std::uint8_t>(4 * n - 4), weights, "", "expected 40");

  // Within the tolerance the weights are renormalised in double (affine invariance).
  std::vector<double> w = weights;
  w[4 * 7 + 1] = 0.75 + 5e-5;
  const BoundSurface renormalised = BoundSurface::prepare(rest, joints, w);
  EXPECT_NEAR(renormalised.influenceWeights[4 * 7] + renormalised.influenceWeights[4 * 7 + 1], 1.0,
              1e-15);
  // The Eigen overload gives the same surface.
  std::vector<Eigen::Vector3d> points(n, Eigen::Vector3d::Constant(0.5));
  EXPECT_EQ(BoundSurface::prepare(points, joints, weights).restVertices, ok.restVertices);
}

}  // namespace
}  // namespace simulcap
