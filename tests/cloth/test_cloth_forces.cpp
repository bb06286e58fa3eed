// The stateless force formulas of libcore/cloth/ClothForces.h against exact references:
// libm's atan2, the paper's stretch law, and central differences of a double-precision
// dihedral angle.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "cloth/ClothForces.h"
#include "cloth/ClothKernels.h"
#include "cloth/ClothModel.h"
#include "cloth/ClothShapes.h"

namespace simulcap {
namespace {

using Vec3d = Eigen::Vector3d;

/// The signed dihedral angle of ClothForces.h in double precision with std::atan2.
double angleD(const Vec3d& x0, const Vec3d& x1, const Vec3d& x2, const Vec3d& x3) {
  const Vec3d e = x1 - x0;
  const Vec3d n1 = e.cross(x2 - x0);
  const Vec3d n2 = (x3 - x0).cross(e);
  return std::atan2(n1.cross(n2).dot(e), e.norm() * n1.dot(n2));
}

/// A hinge on the x axis (edge x0 = 0 to x1 = (2 cm, 0, 0)); wing x2 in the plane z = 0 on
/// the +y side, wing x3 on the -y side rotated about the edge by @p fold (positive: down,
/// away from the +z side both faces' normals point to when flat).
struct Hinge {
  Vec3f x[4];
};
Hinge foldedHinge(float fold, float s2 = 0.4f, float s3 = 0.55f) {
  const float h = 0.017f;
  Hinge g;
  g.x[0] = Vec3f(0, 0, 0);
  g.x[1] = Vec3f(0.02f, 0, 0);
  g.x[2] = Vec3f(0.02f * s2, h, 0);
  g.x[3] = Vec3f(0.02f * s3, -h * std::cos(fold), -h * std::sin(fold));
  return g;
}

TEST(ClothForces, FastAtan2MatchesLibm) {
  double worst = 0.0;
  for (int i = 0; i <= 20000; ++i) {
    const double a = -3.14159265358979 + 2 * 3.14159265358979 * i / 20000.0;
    for (double r : {1e-6, 0.37, 1.0, 250.0}) {
      const float y = static_cast<float>(r * std::sin(a)), x = static_cast<float>(r * std::cos(a));
      worst = std::max(worst, std::abs(fastAtan2(y, x) - std::atan2(double(y), double(x))));
    }
  }
  EXPECT_LT(worst, 4e-7);  // the polynomial's 2e-8 plus float rounding near pi
  EXPECT_EQ(fastAtan2(0.0f, 0.0f), 0.0f);
  EXPECT_FLOAT_EQ(fastAtan2(1.0f, 0.0f), kClothPi / 2);
  EXPECT_FLOAT_EQ(fastAtan2(-1.0f, 0.0f), -kClothPi / 2);
  EXPECT_FLOAT_EQ(fastAtan2(0.0f, -1.0f), kClothPi);
}

TEST(ClothForces, WrapAngle) {
  EXPECT_FLOAT_EQ(wrapAngle(0.5f), 0.5f);
  EXPECT_NEAR(wrapAngle(2 * kClothPi - 0.1f), -0.1f, 1e-6f);
  EXPECT_NEAR(wrapAngle(-2 * kClothPi + 0.1f), 0.1f, 1e-6f);
}

TEST(ClothForces, StretchForceIsKTimesHalfTheLengthChange) {
  // l = 3 cm, L = 2 cm, k = 800: dx = 0.5 cm, F_s = k dx = 4 N on each end, towards the other.
  const float k = 800.0f, rest = 0.02f;
  const Vec3f xi(0, 0, 0), xj(0.03f, 0, 0);
  EXPECT_FLOAT_EQ(stretchDx(0.03f, rest), 0.005f);
  const Vec3f fi = stretchForce(xi, xj, rest, k);
  const Vec3f fj = stretchForce(xj, xi, rest, k);
  EXPECT_NEAR(fi.x(), 4.0f, 1e-5f);
  EXPECT_NEAR(fj.x(), -4.0f, 1e-5f);
  EXPECT_FLOAT_EQ(fi.y(), 0.0f);
  // Compressed: pushes apart.
  EXPECT_LT(stretchForce(xi, Vec3f(0.01f, 0, 0), rest, k).x(), 0.0f);
  // The potential (k/4)(l - L)^2 has derivative k (l - L)/2 = |F_s|.
  const double d = 1e-7;
  EXPECT_NEAR((stretchEnergy(0.03 + d, rest, k) - stretchEnergy(0.03 - d, rest, k)) / (2 * d), 4.0,
              1e-4);
  // Coincident ends: zero force, not NaN.
  EXPECT_TRUE(stretchForce(xi, xi, rest, k).allFinite());
}

TEST(ClothForces, DihedralAngleIsSignedConvexPositive) {
  for (float fold : {0.0f, 0.3f, -0.3f, 1.0472f, -1.0472f, 2.5f, -2.5f}) {
    const Hinge g = foldedHinge(fold);
    EXPECT_NEAR(dihedralAngle(g.x[0], g.x[1], g.x[2], g.x[3]), fold, 2e-6f) << "fold " << fold;
  }
  // The same fold seen from the other face order (swap the edge direction and the wings)
  // is the same angle.
  const Hinge g = foldedHinge(0.7f);
  EXPECT_NEAR(dihedralAngle(g.x[1], g.x[0], g.x[3], g.x[2]), 0.7f, 2e-6f);
}

TEST(ClothForces, GradientMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> jitter(-0.004f, 0.004f);
  for (float fold : {0.0f, 1.0472f, -1.0472f, 0.2f, -2.8f}) {
    for (int trial = 0; trial < 4; ++trial) {
      Hinge g = foldedHinge(fold, 0.3f + 0.1f * trial, 0.6f - 0.15f * trial);
      if (trial > 0) {
        for (auto& p : g.x) p += Vec3f(jitter(rng), jitter(rng), jitter(rng));
      }
      Vec3f grad[4];
      dihedralAngleGradient(g.x[0], g.x[1], g.x[2], g.x[3], grad);
      Vec3d xd[4];
      for (int k = 0; k < 4; ++k) xd[k] = g.x[k].cast<double>();
      double scale = 0.0;
      for (int k = 0; k < 4; ++k) scale = std::max(scale, double(grad[k].norm()));
      ASSERT_TRUE(std::isfinite(scale) && scale > 0.0);
      for (int k = 0; k < 4; ++k) {
        for (int c = 0; c < 3; ++c) {
          const double h = 1e-7;
          Vec3d p[4] = {xd[0], xd[1], xd[2], xd[3]};
          p[k][c] += h;
          const double up = angleD(p[0], p[1], p[2], p[3]);
          p[k][c] -= 2 * h;
          const double dn = angleD(p[0], p[1], p[2], p[3]);
          EXPECT_NEAR(grad[k][c], (up - dn) / (2 * h), 2e-5 * scale)
              << "fold " << fold << " trial " << trial << " vertex " << k << " axis " << c;
        }
      }
    }
  }
}

TEST(ClothForces, GradientIsFiniteAtFlatRest) {
  // Flat: the wing gradients are -n / h (h = 1.7 cm, n = +z): finite, unlike the 0/0 of
  // differentiating acos(n1 . n2) at n1 . n2 = 1.
  const Hinge g = foldedHinge(0.0f);
  Vec3f grad[4];
  dihedralAngleGradient(g.x[0], g.x[1], g.x[2], g.x[3], grad);
  EXPECT_NEAR(grad[2].z(), -1.0f / 0.017f, 1e-2f);
  EXPECT_NEAR(grad[3].z(), -1.0f / 0.017f, 1e-2f);
  EXPECT_NEAR(grad[2].head<2>().norm(), 0.0f, 1e-6f);
}

TEST(ClothForces, TorsionForcesConserveMomentumAndRestore) {
  const float w = 0.05f;
  const float rest = 1.0472f;
  for (float fold : {0.0f, 0.5f, 1.5f, -0.4f}) {
    Hinge g = foldedHinge(fold);
    g.x[2] += Vec3f(0.001f, 0.0f, 0.002f);
    Vec3f f[4];
    torsionForces(g.x[0], g.x[1], g.x[2], g.x[3], rest, w, f);
    Vec3f sum = Vec3f::Zero(), torque = Vec3f::Zero();
    for (int k = 0; k < 4; ++k) {
      sum += f[k];
      torque += g.x[k].cross(f[k]);
    }
    const float scale = f[2].norm() + f[3].norm();
    EXPECT_LT(sum.norm(), 1e-5f * scale);
    EXPECT_LT(torque.norm(), 1e-5f * scale * 0.02f);
    // The moment magnitude: F . grad alpha summed = -w d_alpha |grad|^2 < 0 when folded
    // beyond the rest angle (the forces turn the hinge back).
    Vec3f grad[4];
    dihedralAngleGradient(g.x[0], g.x[1], g.x[2], g.x[3], grad);
    float power = 0.0f, g2 = 0.0f;
    for (int k = 0; k < 4; ++k) power += f[k].dot(grad[k]), g2 += grad[k].squaredNorm();
    const float d = wrapAngle(dihedralAngle(g.x[0], g.x[1], g.x[2], g.x[3]) - rest);
    EXPECT_NEAR(power, -w * d * g2, 1e-4f * std::abs(w * g2));
  }
}

TEST(ClothForces, KernelsMatchTheReferenceFormulas) {
  // The vectorised per-step kernels (ClothKernels.h) against the scalar formulas above, on
  // a crumpled sheet with a non-flat rest (so every hinge and spring is loaded), including
  // a short last batch (hinge count not a multiple of the batch size).
  TriMesh rest = makeClothGrid(13, 9, 0.02f);
  for (Vec3f& p : rest.vertices) p.z() = 0.01f * std::sin(40.0f * p.x()) * std::cos(25.0f * p.y());
  const ClothModel m = ClothModel::fromMesh(rest, 2.0);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> jitter(-0.003f, 0.003f);
  std::vector<Vec4f> x(m.vertexCount());
  for (int i = 0; i < m.vertexCount(); ++i) {
    x[i] = toVec4(rest.vertices[i] + Vec3f(jitter(rng), jitter(rng), jitter(rng)));
  }
  const float k = 800.0f, w = 0.05f;
  const ClothIncidence& inc = m.incidence();
  std::vector<Vec4f> entries(inc.entryCount(), Vec4f::Constant(std::nanf("")));
  evalStretchSprings(m.stretchSprings(), inc, x.data(), k, 0,
                     static_cast<int>(inc.freeSprings.size()), entries.data());
  const float floorSq = 0.81f;  // lever floor 0.9: the jitter crushes some faces below it
  evalTorsionSprings(m.torsionSprings(), inc, x.data(), k, w, floorSq, 0, m.torsionSprings().size(),
                     entries.data());
  std::vector<Vec3f> reference(m.vertexCount(), Vec3f::Zero());
  const StretchSprings& s = m.stretchSprings();
  for (int e = 0; e < s.size(); ++e) {
    const Vec3f f = stretchForce(toVec3(x[s.v0[e]]), toVec3(x[s.v1[e]]), s.restLength[e], k);
    reference[s.v0[e]] += f;
    reference[s.v1[e]] -= f;
  }
  const TorsionSprings& t = m.torsionSprings();
  for (int h = 0; h < t.size(); ++h) {
    const int v[4] = {t.v0[h], t.v1[h], t.v2[h], t.v3[h]};
    Vec3f f[4];
    torsionForces(toVec3(x[v[0]]), toVec3(x[v[1]]), toVec3(x[v[2]]), toVec3(x[v[3]]),
                  t.restAngle[h], w, f, floorSq * t.restNormalSq1[h], floorSq * t.restNormalSq2[h]);
    for (int j = 0; j < 4; ++j) reference[v[j]] += f[j];
  }
  float scale = 0.0f;
  for (const Vec3f& f : reference) scale = std::max(scale, f.norm());
  ASSERT_GT(scale, 0.1f);
  for (int i = 0; i < m.vertexCount(); ++i) {
    Vec4f sum = Vec4f::Zero();
    for (int e = inc.rowBegin[i]; e < inc.rowBegin[i + 1]; ++e) sum += entries[e];
    ASSERT_TRUE(sum.allFinite()) << "vertex " << i << " has an unwritten entry";
    EXPECT_EQ(sum[3], 0.0f);
    EXPECT_LT((toVec3(sum) - reference[i]).norm(), 2e-5f * scale) << "vertex " << i;
  }
}

}  // namespace
}  // namespace simulcap
