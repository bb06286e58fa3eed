// Starting a simulation on a posed body (GarmentDressing.h): binding, skinning, pushing out
// of the body and settling, and the torsion lever guard that keeps crushed faces stable.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "body/BodyMesh.h"
#include "body/DefaultBody.h"
#include "body/Skinning.h"
#include "cloth/BodyCollision.h"
#include "cloth/ClothForces.h"
#include "cloth/ClothKernels.h"
#include "cloth/ClothModel.h"
#include "cloth/ClothParams.h"
#include "cloth/ClothSolver.h"
#include "garment/Garment.h"
#include "garment/GarmentDressing.h"

namespace {

using namespace simulcap;

struct Fixture {
  BodyModel body = makeDefaultBody();
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(body.shapeCount());
  TriMesh trousers = makeGarment(body, beta, GarmentType::kTrousers);
  TriMesh shirt = makeGarment(body, beta, GarmentType::kTShirt);
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

/// A stride in the A-pose: the left thigh forward, the right one back, a bent knee.
BodyPose stridePose() {
  BodyPose p = aPose(50.0);
  p.rotations[kLeftHip] = Eigen::Vector3d(-0.5, 0, 0);
  p.rotations[kRightHip] = Eigen::Vector3d(0.35, 0, 0);
  p.rotations[kRightKnee] = Eigen::Vector3d(0.6, 0, 0);
  return p;
}

std::vector<Vec3f> posed(const GarmentBinding& b, const BodyPose& pose) {
  const Fixture& f = fixture();
  const SkinningModel skin = SkinningModel::prepare(f.body);
  SkinningWorkspace ws(skin);
  skinBody(skin, pose, f.beta, ws);
  return skinGarment(b, ws);
}

TriMesh posedBody(const BodyPose& pose) {
  const Fixture& f = fixture();
  return posedBodyMesh(f.body, pose, f.beta);
}

/// Largest current / rest length over the mesh's edges.
float maxStretchRatio(const TriMesh& rest, const std::vector<Vec3f>& x) {
  float worst = 0.0f;
  for (const Vec3i& t : rest.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      worst = std::max(worst, (x[b] - x[a]).norm() / (rest.vertices[b] - rest.vertices[a]).norm());
    }
  }
  return worst;
}

TEST(GarmentDressing, BindingWeightsAreNormalisedAndTheRestPoseIsExact) {
  const Fixture& f = fixture();
  const GarmentBinding b = bindGarmentToBody(f.body, f.beta, f.trousers);
  ASSERT_EQ(b.vertexCount(), static_cast<int>(f.trousers.vertices.size()));
  for (int i = 0; i < b.vertexCount(); ++i) {
    float sum = 0.0f;
    for (float w : b.weights[i]) {
      EXPECT_GE(w, 0.0f);
      sum += w;
    }
    EXPECT_NEAR(sum, 1.0f, 1e-5f) << "vertex " << i;
  }
  const std::vector<Vec3f> x = posed(b, BodyPose{});
  for (int i = 0; i < b.vertexCount(); ++i) {
    EXPECT_LT((x[i] - f.trousers.vertices[i]).norm(), 1e-5f) << "vertex " << i;
  }
  // Trouser legs follow their own legs: a point low on the left leg takes the left knee
  // or ankle, never a right-leg joint.
  const std::vector<Vec3f>& v = f.trousers.vertices;
  const int low = static_cast<int>(
      std::min_element(v.begin(), v.end(), [](const Vec3f& p, const Vec3f& q) {
        return p.y() + (p.x() < 0 ? 1.0f : 0.0f) < q.y() + (q.x() < 0 ? 1.0f : 0.0f);
      }) - v.begin());
  ASSERT_GT(v[low].x(), 0.0f);  // the body's left side is +x
  EXPECT_TRUE(b.joints[low][0] == kLeftKnee || b.joints[low][0] == kLeftAnkle)
      << "joint " << b.joints[low][0];
}

TEST(GarmentDressing, SmoothedWeightsKeepTheCrotchFromTearing) {
  // Without smoothing, neighbouring crotch vertices bound to opposite thighs stretch their
  // edges several times over in a stride; smoothing over the garment keeps them moderate.
  const Fixture& f = fixture();
  const BodyPose pose = stridePose();
  const float raw = maxStretchRatio(f.trousers, posed(bindGarmentToBody(f.body, f.beta, f.trousers, 0), pose));
  const float smooth = maxStretchRatio(f.trousers, posed(bindGarmentToBody(f.body, f.beta, f.trousers, 10), pose));
  EXPECT_GT(raw, 2.0f);
  EXPECT_LT(smooth, 0.75f * raw);
  EXPECT_LT(smooth, 2.0f);
}

TEST(GarmentDressing, ResolvePenetrationMovesOnlyTheVerticesInsideOrTooClose) {
  const TriMesh body = posedBody(BodyPose{});
  std::vector<Vec3f> pts = {Vec3f(0.0f, 1.2f, 0.0f),   // inside the torso
                            Vec3f(0.0f, 1.2f, 1.0f)};  // 1 m in front: untouched
  const std::vector<int> moved = resolveBodyPenetration(body, 0.004f, pts);
  EXPECT_EQ(moved, std::vector<int>{0});
  EXPECT_EQ(pts[1], Vec3f(0.0f, 1.2f, 1.0f));
  const std::vector<double> d = signedDistanceToClosedMesh(body, pts);
  EXPECT_NEAR(d[0], 0.004, 2e-4);
}

TEST(GarmentDressing, ShirtAndTrousersSettleOnAStrideWithoutPenetration) {
  // The start of a simulation, on the paper's constants (middle material): skin
  // to the first pose, push out, settle. It must stay finite and outside the body.
  const Fixture& f = fixture();
  TriMesh both = f.shirt;
  appendMesh(both, f.trousers);
  const BodyPose pose = stridePose();
  const GarmentBinding b = bindGarmentToBody(f.body, f.beta, both);
  const TriMesh body = posedBody(pose);
  ClothParams params;
  ClothSolver solver(ClothModel::fromMesh(both, params.arealDensity()), params);
  solver.setGravityDirection(Vec3f(0, -1, 0));
  BodyCollider collider(body.faces, body.vertices, BodyCollisionParams{}, bodyCollisionParts(f.body));
  DressingParams dressing;
  dressing.settleFrames = 10;
  ASSERT_NO_THROW(dressAndSettle(solver, collider, body, posed(b, pose), dressing));
  const std::vector<Vec3f> x = solver.positions();
  const std::vector<double> d = signedDistanceToClosedMesh(body, x);
  int inside = 0;
  for (double di : d) inside += di < -0.002 ? 1 : 0;
  EXPECT_EQ(inside, 0);
  // Settling: under 0.1 m/s on average (the damping's terminal speed is ~0.1 m/s).
  const double kinetic = solver.energy().kinetic;
  EXPECT_LT(kinetic, 0.5 * solver.model().totalMass() * 0.1 * 0.1);
}

TEST(TorsionLeverFloor, CrushedFacesGetBoundedTorqueFreeForces) {
  // A flat hinge of 2 cm edges (wing heights 1.7 cm) whose wing x2 is pushed onto the
  // shared edge and folded a little: the exact gradient is 1/h, about 10^6 times the rest
  // lever. With the floor (f = |N_rest|^2) the whole gradient is scaled by lambda =
  // min(1, |N1|^2 / f1, |N2|^2 / f2): |F_2| <= w |d_alpha| / h_rest, fading as the face (and
  // its normal) vanishes, and the four forces stay a multiple of the exact ones, so they
  // sum to zero and exert no torque.
  const Vec3f x0(0, 0, 0), x1(0.02f, 0, 0), x3(0.01f, -0.017f, 0);
  const Vec3f rest2(0.01f, 0.017f, 0);
  const Vec3f e = x1 - x0;
  const float restSq1 = e.cross(rest2 - x0).squaredNorm();
  const float restSq2 = (x3 - x0).cross(e).squaredNorm();
  for (const float h : {0.017e-6f, 0.017e-3f, 0.003f, 0.5f * 0.017f}) {
    const Vec3f crushed(0.01f, h, h);  // height ~1.4 h over the edge, folded by 45 degrees
    const Vec3f x[4] = {x0, x1, crushed, x3};
    Vec3f exact[4], guarded[4];
    torsionForces(x0, x1, crushed, x3, 0.0f, 0.05f, exact);
    torsionForces(x0, x1, crushed, x3, 0.0f, 0.05f, guarded, restSq1, restSq2);
    const float wd = 0.05f * std::abs(wrapAngle(dihedralAngle(x0, x1, crushed, x3)));
    ASSERT_GT(wd, 0.01f);
    const float bound = wd / 0.017f;
    EXPECT_NEAR(exact[2].norm(), wd / (std::sqrt(2.0f) * h), 1e-3f * wd / h) << "h " << h;
    EXPECT_LE(guarded[2].norm(), 1.001f * bound) << "h " << h;
    // One factor for all four vertices.
    const float lambda = guarded[2].norm() / exact[2].norm();
    EXPECT_LT(lambda, 1.0f) << "h " << h;
    for (int k = 0; k < 4; ++k)
      EXPECT_LT((guarded[k] - lambda * exact[k]).norm(), 1e-4f * bound + 1e-5f * guarded[k].norm())
          << "h " << h << " vertex " << k;
    // Momentum: zero net force and zero net torque (about the origin and about x3).
    Vec3f sum = Vec3f::Zero(), torque = Vec3f::Zero(), torque3 = Vec3f::Zero();
    for (int k = 0; k < 4; ++k) {
      sum += guarded[k];
      torque += x[k].cross(guarded[k]);
      torque3 += (x[k] - x3).cross(guarded[k]);
    }
    EXPECT_LT(sum.norm(), 1e-5f * bound) << "h " << h;
    // |torque| against the scale of a single vertex's moment (lever 2 cm).
    EXPECT_LT(torque.norm(), 1e-5f * 0.02f * bound) << "h " << h;
    EXPECT_LT(torque3.norm(), 1e-5f * 0.02f * bound) << "h " << h;
  }
}

TEST(TorsionLeverFloor, KernelMatchesTheReferenceAndIsTorqueFree) {
  // The per-step kernel on a crushed fold (the case: a 3 mm face folded 0.5 rad)
  // against the scalar reference, and its net torque against the unguarded forces' scale.
  TriMesh m;
  m.vertices = {Vec3f(0, 0, 0), Vec3f(0.02f, 0, 0), Vec3f(0.01f, 0.017f, 0), Vec3f(0.01f, -0.017f, 0)};
  m.faces = {Vec3i(0, 1, 2), Vec3i(1, 0, 3)};
  const ClothModel model = ClothModel::fromMesh(m, 2.9f);
  ASSERT_EQ(model.torsionSprings().size(), 1);
  const float hc = 0.003f;  // crushed height, folded by 0.5 rad about the edge
  std::vector<Vec4f> x = {toVec4(m.vertices[0]), toVec4(m.vertices[1]),
                          toVec4(Vec3f(0.01f, hc * std::cos(0.5f), hc * std::sin(0.5f))),
                          toVec4(m.vertices[3])};
  const ClothIncidence& inc = model.incidence();
  std::vector<Vec4f> forces(inc.entryCount(), Vec4f::Zero());
  evalTorsionSprings(model.torsionSprings(), inc, x.data(), 0.0f, 0.05f, 1.0f, 0, 1, forces.data());
  Vec3f f[4] = {Vec3f::Zero(), Vec3f::Zero(), Vec3f::Zero(), Vec3f::Zero()};
  for (int v = 0; v < 4; ++v)
    for (int k = inc.rowBegin[v]; k < inc.rowBegin[v + 1]; ++k) f[v] += toVec3(forces[k]);
  const TorsionSprings& t = model.torsionSprings();
  const int id[4] = {t.v0[0], t.v1[0], t.v2[0], t.v3[0]};
  Vec3f ref[4];
  torsionForces(toVec3(x[id[0]]), toVec3(x[id[1]]), toVec3(x[id[2]]), toVec3(x[id[3]]),
                t.restAngle[0], 0.05f, ref, t.restNormalSq1[0], t.restNormalSq2[0]);
  Vec3f torque = Vec3f::Zero();
  float scale = 0.0f;
  for (int k = 0; k < 4; ++k) {
    EXPECT_LT((f[id[k]] - ref[k]).norm(), 1e-4f * ref[k].norm() + 1e-9f) << k;
    torque += toVec3(x[id[k]]).cross(f[id[k]]);
    scale = std::max(scale, 0.02f * f[id[k]].norm());
  }
  ASSERT_GT(scale, 0.0f);
  EXPECT_LT(torque.norm(), 1e-5f * scale) << torque.norm() << " N m";
}

}  // namespace

namespace {

TEST(BodyColliderSearch, MatchesBruteForceAtAnyAlphaWithOrWithoutAHint) {
  // The grid keeps frame-start boxes and bounds the motion per triangle; the answer must
  // be the exact closest triangle of the interpolated body (ties: lowest index).
  using namespace simulcap;
  const TriMesh s0 = makeUvSphere(Vec3f(0, 0, 0), 0.3f, 40, 60);
  std::vector<Vec3f> s1 = s0.vertices;
  for (Vec3f& v : s1) v += Vec3f(0.03f, 0.1f * v.y(), 0.0f);  // moves and stretches
  BodyCollider c(s0.faces, s0.vertices);
  c.setBodyPositions(s1);
  c.buildGrid();
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.4f, 0.4f);
  int found = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3f p(u(rng), u(rng), u(rng));
    const float alpha = 0.25f * (k % 5);
    const int hint = k % 4 == 0 ? -1 : (k * 37) % static_cast<int>(s0.faces.size());
    Vec3f bary;
    const int t = c.search(p, alpha, bary, hint);
    int bt = -1;
    float bd = c.cutoff() * c.cutoff();
    for (int f = 0; f < static_cast<int>(s0.faces.size()); ++f) {
      const Vec3i& F = s0.faces[f];
      auto at = [&](int j) { return (1.0f - alpha) * s0.vertices[j] + alpha * s1[j]; };
      Vec3f b;
      const float d2 = (closestPointOnTriangle(p, at(F[0]), at(F[1]), at(F[2]), b) - p).squaredNorm();
      if (d2 < bd || (d2 == bd && bt >= 0 && f < bt)) bd = d2, bt = f;
    }
    ASSERT_EQ(t, bt) << "query " << k << " alpha " << alpha;
    found += t >= 0 ? 1 : 0;
  }
  EXPECT_GT(found, 200);  // the cutoff region is actually exercised
}

}  // namespace
