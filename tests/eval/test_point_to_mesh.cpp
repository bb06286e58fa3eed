// Point-to-mesh and point-to-point-set distances: analytic distances to a tessellated
// sphere (bounded by the inscribed polytope) and to a square, closest points on their
// faces, the parallel batch equal to single queries for any thread count, bad input.

#include "eval/PointToMesh.h"
#include "mesh/TriMesh.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <stdexcept>

namespace simulcap {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3f randomDirection(std::mt19937& rng) {
  std::normal_distribution<float> n(0.0f, 1.0f);
  return Vec3f(n(rng), n(rng), n(rng)).normalized();
}

/// Distance from @p p to the plane of face @p f and its barycentrics there.
void onFace(const TriMesh& m, int f, const Vec3f& p, float& plane_distance, Vec3f& bary) {
  const Vec3f a = m.vertices[m.faces[f][0]], b = m.vertices[m.faces[f][1]],
              c = m.vertices[m.faces[f][2]];
  const Vec3f n = (b - a).cross(c - a);
  plane_distance = std::abs(n.normalized().dot(p - a));
  const float area2 = n.norm();
  bary = Vec3f((b - p).cross(c - p).dot(n) / (area2 * area2),
               (c - p).cross(a - p).dot(n) / (area2 * area2),
               (a - p).cross(b - p).dot(n) / (area2 * area2));
}

TEST(PointToMesh, SphereDistanceWithinTessellationBounds) {
  const Vec3f c(0.1f, -0.2f, 0.3f);
  const int rings = 32, segments = 64;
  const TriMesh sphere = makeUvSphere(c, 1.0f, rings, segments);
  const PointToMesh dist(sphere);
  EXPECT_EQ(dist.faceCount(), sphere.faceCount());
  // The mesh is inscribed in the unit sphere and contains the ball of radius cos(rho),
  // rho the largest angular circumradius of a face (at most half a UV cell's diagonal).
  const double rho = 0.5 * std::hypot(kPi / rings, 2 * kPi / segments);
  const float inner = float(std::cos(rho));  // 1 - 3.6e-3
  std::mt19937 rng(7);
  for (float radius : {0.0f, 0.5f, 0.9f, 1.2f, 3.0f}) {
    for (int k = 0; k < 50; ++k) {
      const Vec3f q = c + radius * randomDirection(rng);
      const ClosestPoint cp = dist.closest(q);
      // Outside: R - 1 <= d <= R - cos(rho); inside: cos(rho) - R <= d <= 1 - R.
      const float lo = radius >= 1 ? radius - 1 : inner - radius;
      const float hi = radius >= 1 ? radius - inner : 1 - radius;
      EXPECT_GE(cp.distance, lo - 1e-6f) << radius;
      EXPECT_LE(cp.distance, hi + 1e-6f) << radius;
      EXPECT_NEAR((cp.point - q).norm(), cp.distance, 1e-5f);
      EXPECT_NEAR((cp.point - c).norm(), 1.0f, 1.0f - inner + 1e-5f);
      ASSERT_GE(cp.face, 0);
      ASSERT_LT(cp.face, int(sphere.faceCount()));
      float plane = 0;
      Vec3f bary;
      onFace(sphere, cp.face, cp.point, plane, bary);
      EXPECT_LT(plane, 1e-5f);
      EXPECT_GE(bary.minCoeff(), -1e-4f);
      EXPECT_FLOAT_EQ(dist.distance(q), cp.distance);
    }
  }
}

TEST(PointToMesh, SquareDistancesAreExact) {
  // makeQuad with normal z spans [-1, 1]^2 in the plane z = 0.5.
  const TriMesh quad = makeQuad(Vec3f(0, 0, 0.5f), Vec3f::UnitZ(), 2.0f, 4);
  const PointToMesh dist(quad);
  // Over the interior: the height; beyond an edge: distance to the edge; beyond a corner:
  // distance to the corner.
  EXPECT_NEAR(dist.distance(Vec3f(0.3f, -0.2f, 1.25f)), 0.75f, 1e-6f);
  EXPECT_NEAR(dist.distance(Vec3f(0.3f, -0.2f, 0.5f)), 0.0f, 1e-6f);
  EXPECT_NEAR(dist.distance(Vec3f(-0.7f, 0.9f, -0.1f)), 0.6f, 1e-6f);
  EXPECT_NEAR(dist.distance(Vec3f(1.5f, 0.0f, 0.9f)), std::hypot(0.5f, 0.4f), 1e-6f);
  EXPECT_NEAR(dist.distance(Vec3f(2.0f, 3.0f, 1.5f)), std::sqrt(1.0f + 4.0f + 1.0f), 1e-6f);
  const ClosestPoint cp = dist.closest(Vec3f(1.5f, -2.0f, 0.5f));
  EXPECT_NEAR((cp.point - Vec3f(1.0f, -1.0f, 0.5f)).norm(), 0.0f, 1e-6f);
  const ClosestPoint above = dist.closest(Vec3f(0.3f, -0.2f, 2.0f));
  EXPECT_NEAR((above.point - Vec3f(0.3f, -0.2f, 0.5f)).norm(), 0.0f, 1e-6f);
  float plane = 0;
  Vec3f bary;
  onFace(quad, above.face, above.point, plane, bary);
  EXPECT_GE(bary.minCoeff(), -1e-5f) << "the face index must be the face holding the point";
}

TEST(PointToMesh, BatchEqualsSingleQueriesForAnyThreadCount) {
  const TriMesh sphere = makeUvSphere(Vec3f(0, 0, 2), 0.5f, 24, 48);
  const PointToMesh dist(sphere);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Vec3f> queries(5000);
  for (Vec3f& q : queries) q = Vec3f(u(rng), u(rng), 2 + u(rng));
  const std::vector<ClosestPoint> many = dist.closest(queries);
  const std::vector<float> d = dist.distances(queries);
  std::vector<float> d_one_thread;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    d_one_thread = dist.distances(queries);
  }
  ASSERT_EQ(many.size(), queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const ClosestPoint one = dist.closest(queries[i]);
    ASSERT_EQ(many[i].distance, one.distance);
    ASSERT_EQ(many[i].face, one.face);
    ASSERT_EQ(many[i].point, one.point);
    ASSERT_EQ(d[i], one.distance);
    ASSERT_EQ(d_one_thread[i], one.distance);
  }
}

TEST(PointToMesh, MovedTreeStillAnswers) {
  PointToMesh a(makeQuad(Vec3f::Zero(), Vec3f::UnitZ(), 2.0f, 1));
  PointToMesh b = std::move(a);
  EXPECT_NEAR(b.distance(Vec3f(0, 0, 0.25f)), 0.25f, 1e-7f);
}

TEST(PointToMesh, DegenerateFaceActsAsSegment) {
  TriMesh m;
  m.vertices = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(2, 0, 0)};  // collinear: zero area
  m.faces = {Vec3i(0, 1, 2)};
  const PointToMesh dist(m);
  EXPECT_NEAR(dist.distance(Vec3f(1.5f, 0.3f, 0.4f)), 0.5f, 1e-6f);
  EXPECT_NEAR(dist.distance(Vec3f(3.0f, 0.0f, 0.0f)), 1.0f, 1e-6f);
}

TEST(PointToMesh, BadInputThrows) {
  EXPECT_THROW(PointToMesh(TriMesh{}), std::invalid_argument);
  TriMesh bad = makeQuad(Vec3f::Zero(), Vec3f::UnitZ(), 1.0f, 1);
  bad.faces[0][1] = 99;
  EXPECT_THROW(PointToMesh{bad}, std::invalid_argument);
  TriMesh nan_mesh = makeQuad(Vec3f::Zero(), Vec3f::UnitZ(), 1.0f, 1);
  nan_mesh.vertices[0].x() = std::nanf("");
  EXPECT_THROW(PointToMesh{nan_mesh}, std::invalid_argument);

  const PointToMesh dist(makeQuad(Vec3f::Zero(), Vec3f::UnitZ(), 1.0f, 1));
  const Vec3f nan_point(0, std::nanf(""), 0);
  EXPECT_THROW(dist.closest(nan_point), std::invalid_argument);
  EXPECT_THROW(dist.distances({Vec3f::Zero(), nan_point}), std::invalid_argument);
  EXPECT_TRUE(dist.distances({}).empty());
}

TEST(PointToPointSet, MatchesBruteForce) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<Vec3f> points(2000), queries(500);
  for (Vec3f& p : points) p = Vec3f(u(rng), u(rng), u(rng));
  for (Vec3f& q : queries) q = 1.5f * Vec3f(u(rng), u(rng), u(rng));
  const PointToPointSet set(points);
  EXPECT_EQ(set.size(), points.size());
  const std::vector<float> d = set.distances(queries);
  for (std::size_t i = 0; i < queries.size(); ++i) {
    float best = 1e30f;
    for (const Vec3f& p : points) best = std::min(best, (p - queries[i]).norm());
    ASSERT_NEAR(d[i], best, 1e-6f);
    ASSERT_NEAR((points[set.nearest(queries[i])] - queries[i]).norm(), best, 1e-6f);
  }
  EXPECT_THROW(PointToPointSet(std::vector<Vec3f>{}), std::invalid_argument);
  EXPECT_THROW(PointToPointSet({Vec3f(0, 0, std::nanf(""))}), std::invalid_argument);
}

}  // namespace
}  // namespace simulcap
