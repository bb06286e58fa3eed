// Surface sampling (seeded, area-weighted, uniform inside a triangle) and the symmetric
// distances: percentile interpolation, a mesh against itself, a plane against its copy
// translated along the normal, concentric spheres, point-set variants, bad input.

#include "eval/Chamfer.h"
#include "eval/PointToMesh.h"
#include "eval/SurfaceSampling.h"
#include "mesh/TriMesh.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <cmath>
#include <stdexcept>

namespace simulcap {
namespace {

constexpr double kPi = 3.14159265358979323846;

TriMesh translated(TriMesh m, const Vec3f& t) {
  for (Vec3f& v : m.vertices) v += t;
  return m;
}

/// Two disjoint axis-aligned squares in z = 0: side 1 at x in [-3, -2], side 2 at x in [2, 4].
TriMesh twoSquares() {
  TriMesh a = makeQuad(Vec3f(-2.5f, 0, 0), Vec3f::UnitZ(), 1.0f, 2);
  const TriMesh b = makeQuad(Vec3f(3.0f, 0, 0), Vec3f::UnitZ(), 2.0f, 3);
  const int offset = int(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const Vec3i& f : b.faces) a.faces.push_back(f + Vec3i::Constant(offset));
  a.normals.clear();
  return a;
}

TEST(SurfaceSampling, SameSeedSameSamplesAndOnTheSurface) {
  const TriMesh sphere = makeUvSphere(Vec3f(0, 0, 1), 0.5f, 16, 32);
  const SurfaceSamples s1 = sampleSurface(sphere, 1000, 42);
  const SurfaceSamples s2 = sampleSurface(sphere, 1000, 42);
  const SurfaceSamples s3 = sampleSurface(sphere, 1000, 43);
  ASSERT_EQ(s1.points.size(), 1000u);
  ASSERT_EQ(s1.faces.size(), 1000u);
  EXPECT_EQ(s1.points, s2.points);
  EXPECT_EQ(s1.faces, s2.faces);
  EXPECT_NE(s1.points, s3.points);
  const PointToMesh dist(sphere);
  for (std::size_t i = 0; i < s1.points.size(); ++i) {
    const ClosestPoint cp = dist.closest(s1.points[i]);
    ASSERT_LT(cp.distance, 1e-6f);
    // On its own face: the distance to that face alone is zero too.
    TriMesh face;
    face.vertices = sphere.vertices;
    face.faces = {sphere.faces[s1.faces[i]]};
    ASSERT_LT(PointToMesh(face).distance(s1.points[i]), 1e-6f);
  }
}

TEST(SurfaceSampling, AreaWeightedAcrossFaces) {
  // Areas 1 and 4: a fifth of the samples on the small square (binomial, 5 sigma band).
  const TriMesh m = twoSquares();
  EXPECT_NEAR(surfaceArea(m), 5.0, 1e-6);
  const int n = 20000;
  const SurfaceSamples s = sampleSurface(m, n, 1);
  int small = 0;
  for (const Vec3f& p : s.points) {
    ASSERT_NEAR(p.z(), 0.0f, 1e-7f);
    const bool in_small = p.x() >= -3.0f && p.x() <= -2.0f && std::abs(p.y()) <= 0.5f;
    const bool in_big = p.x() >= 2.0f && p.x() <= 4.0f && std::abs(p.y()) <= 1.0f;
    ASSERT_TRUE(in_small || in_big) << p.transpose();
    small += in_small;
  }
  const double sigma = std::sqrt(0.2 * 0.8 / n);
  EXPECT_NEAR(double(small) / n, 0.2, 5 * sigma);
}

TEST(SurfaceSampling, UniformInsideATriangle) {
  // The mean of uniform samples is the centroid, and a quarter of them lie in the corner
  // triangle cut at half height (area 1/4). Without the sqrt in the formula both fail.
  TriMesh t;
  t.vertices = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
  t.faces = {Vec3i(0, 1, 2)};
  const int n = 40000;
  const SurfaceSamples s = sampleSurface(t, n, 5);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  int corner = 0;
  for (const Vec3f& p : s.points) {
    mean += p.cast<double>();
    corner += (p.x() + p.y() >= 0.5f) ? 0 : 1;  // the corner at vertex 0, area 1/8 of 1/2
  }
  mean /= n;
  // Each coordinate: variance 1/18, so sigma of the mean sqrt(1/18/n).
  const double sigma_mean = std::sqrt(1.0 / 18.0 / n);
  EXPECT_NEAR(mean.x(), 1.0 / 3.0, 5 * sigma_mean);
  EXPECT_NEAR(mean.y(), 1.0 / 3.0, 5 * sigma_mean);
  EXPECT_NEAR(double(corner) / n, 0.25, 5 * std::sqrt(0.25 * 0.75 / n));
}

TEST(SurfaceSampling, BadInputThrows) {
  EXPECT_THROW(sampleSurface(TriMesh{}, 10, 0), std::invalid_argument);
  TriMesh flat;
  flat.vertices = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(2, 0, 0)};
  flat.faces = {Vec3i(0, 1, 2)};
  EXPECT_THROW(sampleSurface(flat, 10, 0), std::invalid_argument);
}

TEST(Chamfer, PercentileInterpolatesOrderStatistics) {
  const std::vector<float> v = {5, 1, 4, 2, 3};
  EXPECT_DOUBLE_EQ(percentile(v, 0), 1.0);
  EXPECT_DOUBLE_EQ(percentile(v, 25), 2.0);
  EXPECT_DOUBLE_EQ(percentile(v, 50), 3.0);
  EXPECT_NEAR(percentile(v, 90), 4.6, 1e-12);
  EXPECT_DOUBLE_EQ(percentile(v, 100), 5.0);
  EXPECT_DOUBLE_EQ(percentile({7}, 95), 7.0);
  const DistanceStats s = distanceStats({3, 4}, 50);
  EXPECT_EQ(s.count, 2u);
  EXPECT_DOUBLE_EQ(s.mean, 3.5);
  EXPECT_DOUBLE_EQ(s.rms, std::sqrt(12.5));
  EXPECT_DOUBLE_EQ(s.percentile, 3.5);
  EXPECT_DOUBLE_EQ(s.percentile_q, 50);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
}

TEST(Chamfer, DirectionsWeighEquallyWhateverTheSampleCounts) {
  const ChamferResult r = chamferFromDistances({1, 1, 1, 1}, {3}, 50);
  EXPECT_DOUBLE_EQ(r.chamfer, 2.0);
  EXPECT_DOUBLE_EQ(r.rms, std::sqrt(5.0));
  EXPECT_DOUBLE_EQ(r.percentile, 3.0);
  EXPECT_DOUBLE_EQ(r.hausdorff, 3.0);
  EXPECT_EQ(r.a_to_b.count, 4u);
  EXPECT_EQ(r.b_to_a.count, 1u);
}

TEST(Chamfer, MeshAgainstItselfIsZero) {
  const TriMesh sphere = makeUvSphere(Vec3f(0.2f, 0, 1.5f), 0.4f, 24, 48);
  ChamferOptions opt;
  opt.samples = 5000;
  const ChamferResult r = chamfer(sphere, sphere, opt);
  EXPECT_LT(r.chamfer, 1e-7);
  EXPECT_LT(r.hausdorff, 1e-6);
  EXPECT_EQ(r.a_to_b.count, 5000u);
  EXPECT_EQ(r.b_to_a.count, 5000u);
  // Same options, same answer.
  const ChamferResult again = chamfer(sphere, sphere, opt);
  EXPECT_EQ(r.chamfer, again.chamfer);
}

TEST(Chamfer, PlaneTranslatedAlongItsNormalGivesTheTranslation) {
  const Vec3f n = Vec3f(1, 2, 2).normalized();
  const TriMesh a = makeQuad(Vec3f(0, 0, 1), n, 1.0f, 8);
  const float t = 0.03f;
  const TriMesh b = translated(a, t * n);
  ChamferOptions opt;
  opt.samples = 4000;
  opt.percentile = 90;
  const ChamferResult r = chamfer(a, b, opt);
  EXPECT_NEAR(r.chamfer, t, 1e-6);
  EXPECT_NEAR(r.rms, t, 1e-6);
  EXPECT_NEAR(r.percentile, t, 1e-6);
  EXPECT_NEAR(r.hausdorff, t, 1e-6);
  EXPECT_NEAR(r.a_to_b.mean, t, 1e-6);
  EXPECT_NEAR(r.b_to_a.mean, t, 1e-6);
  EXPECT_DOUBLE_EQ(r.a_to_b.percentile_q, 90);

  // The plane moved sideways in itself by s: the overlap is at distance 0, the strip that
  // left it at up to s, so the chamfer lies strictly between 0 and s.
  const Vec3f side = n.cross(Vec3f::UnitX()).normalized();
  const ChamferResult slid = chamfer(a, translated(a, 0.1f * side), opt);
  EXPECT_GT(slid.chamfer, 0.001);
  EXPECT_LT(slid.chamfer, 0.1);
  EXPECT_NEAR(slid.hausdorff, 0.1, 1e-3);
}

TEST(Chamfer, ConcentricSpheresDifferByTheRadii) {
  const int rings = 32, segments = 64;
  const TriMesh a = makeUvSphere(Vec3f(0, 0, 2), 0.5f, rings, segments);
  const TriMesh b = makeUvSphere(Vec3f(0, 0, 2), 0.55f, rings, segments);
  ChamferOptions opt;
  opt.samples = 3000;
  const ChamferResult r = chamfer(a, b, opt);
  // Each mesh lies between radius R cos(rho) and R: distances within 0.05 -+ 0.55 (1 - cos rho).
  const double rho = 0.5 * std::hypot(kPi / rings, 2 * kPi / segments);
  const double slack = 0.55 * (1 - std::cos(rho));
  EXPECT_NEAR(r.chamfer, 0.05, slack);
  EXPECT_NEAR(r.a_to_b.mean, 0.05, slack);
  EXPECT_NEAR(r.b_to_a.mean, 0.05, slack);
  EXPECT_NEAR(r.hausdorff, 0.05, slack);
}

TEST(Chamfer, PointSetVariants) {
  // A grid of points with spacing 0.1 and its copy 0.02 along the normal: every nearest
  // neighbour is the moved copy of the point, so all distances are exactly 0.02.
  std::vector<Vec3f> grid, moved;
  for (int i = 0; i < 11; ++i) {
    for (int j = 0; j < 11; ++j) {
      grid.emplace_back(0.1f * i - 0.5f, 0.1f * j - 0.5f, 1.0f);
      moved.push_back(grid.back() + Vec3f(0, 0, 0.02f));
    }
  }
  const ChamferResult pp = chamfer(grid, moved);
  EXPECT_NEAR(pp.chamfer, 0.02, 1e-6);
  EXPECT_NEAR(pp.hausdorff, 0.02, 1e-6);
  EXPECT_EQ(chamfer(grid, grid).chamfer, 0.0);

  // Points against the square they sample, moved 0.02 off it: d(a, B) = 0.02 exactly; the
  // square's samples are at most half a grid diagonal sideways from a point.
  const TriMesh square = makeQuad(Vec3f(0, 0, 1), Vec3f::UnitZ(), 1.0f, 4);
  ChamferOptions opt;
  opt.samples = 2000;
  const ChamferResult pm = chamfer(moved, square, opt);
  EXPECT_NEAR(pm.a_to_b.mean, 0.02, 1e-6);
  EXPECT_NEAR(pm.a_to_b.max, 0.02, 1e-6);
  EXPECT_GE(pm.b_to_a.mean, 0.02 - 1e-6);
  EXPECT_LE(pm.b_to_a.max, std::hypot(0.02, 0.05 * std::sqrt(2.0)) + 1e-6);

  // The caller's own samples: the vertices of both meshes.
  const TriMesh lifted = translated(square, Vec3f(0, 0, 0.02f));
  const ChamferResult own = chamferSamples(square.vertices, square, lifted.vertices, lifted);
  EXPECT_NEAR(own.chamfer, 0.02, 1e-6);
  EXPECT_EQ(own.a_to_b.count, square.vertices.size());
}

TEST(Chamfer, BadInputThrows) {
  const TriMesh square = makeQuad(Vec3f(0, 0, 1), Vec3f::UnitZ(), 1.0f, 2);
  EXPECT_THROW(distanceStats({}), std::invalid_argument);
  EXPECT_THROW(distanceStats({1.0f, std::nanf("")}), std::invalid_argument);
  EXPECT_THROW(distanceStats({-1.0f}), std::invalid_argument);
  EXPECT_THROW(percentile({1.0f}, 101), std::invalid_argument);
  EXPECT_THROW(chamfer(TriMesh{}, square), std::invalid_argument);
  EXPECT_THROW(chamfer(std::vector<Vec3f>{}, square), std::invalid_argument);
  EXPECT_THROW(chamfer({Vec3f(0, 0, std::nanf(""))}, square), std::invalid_argument);
  ChamferOptions none;
  none.samples = 0;
  EXPECT_THROW(chamfer(square, square, none), std::invalid_argument);
  ChamferOptions bad_q;
  bad_q.percentile = -1;
  EXPECT_THROW(chamfer(square, square, bad_q), std::invalid_argument);
  EXPECT_THROW(chamferSamples({}, square, square.vertices, square), std::invalid_argument);
}

}  // namespace
}  // namespace simulcap
