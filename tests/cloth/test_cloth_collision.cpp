// Collision handling of the mass-spring cloth (libcore/cloth/BodyCollision.h,
// ClothCcd.h): the closest-point kernel, a sheet dropped on a sphere and on a moving capsule
// with zero penetrating vertices over 10,000 steps for the three materials, a fast body
// pushing the cloth, thread-count independence, and the continuous (Provot 1997) tests:
// kernels, a vertex at 300 m/s, two sheets on a sphere, two garment-like tubes on a moving
// capsule (layer order, with a control run without CCD that does cross), fast vertices
// that leave the cached candidates within a frame, and thread-count independence.

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "cloth/BodyCollision.h"
#include "cloth/ClothCcd.h"
#include "cloth/ClothShapes.h"
#include "cloth/ClothSolver.h"

#include "ClothTestShapes.h"
#include "Expect.h"

namespace simulcap {
namespace {

using test::makeCapsuleX;

ClothParams materialParams(const std::string& material) {
  return ClothParams::forMaterial(material);
}

/// Ray-parity inside test for a closed mesh (brute force; a skewed ray direction).
bool insideClosed(const std::vector<Vec3f>& v, const std::vector<Vec3i>& faces,
                  const Vec3f& p) {
  const Vec3f d = Vec3f(0.5773f, 0.3123f, 0.7543f).normalized();
  int hits = 0;
  for (const Vec3i& f : faces) {
    const Vec3f e1 = v[f[1]] - v[f[0]], e2 = v[f[2]] - v[f[0]];
    const Vec3f h = d.cross(e2);
    const double a = e1.dot(h);
    if (std::abs(a) < 1e-14) continue;
    const Vec3f s = p - v[f[0]];
    const double u = s.dot(h) / a;
    if (u < 0.0 || u > 1.0) continue;
    const Vec3f q = s.cross(e1);
    const double w = d.dot(q) / a;
    if (w < 0.0 || u + w > 1.0) continue;
    if (e2.dot(q) / a > 0.0) ++hits;
  }
  return hits % 2 == 1;
}

/// Unsigned distance to the mesh surface (brute force).
float surfaceDistance(const std::vector<Vec3f>& v, const std::vector<Vec3i>& faces,
                      const Vec3f& p) {
  float best = 1e30f;
  for (const Vec3i& f : faces) {
    Vec3f b;
    best = std::min(best, (closestPointOnTriangle(p, v[f[0]], v[f[1]], v[f[2]], b) - p).norm());
  }
  return best;
}

struct PenetrationCount {
  int inside = 0;
  float minDistance = 1e30f;  ///< over the vertices outside
};

PenetrationCount countPenetrations(const ClothSolver& s, const std::vector<Vec3f>& body,
                                   const std::vector<Vec3i>& faces, bool distances) {
  Vec3f lo = body[0], hi = body[0];
  for (const Vec3f& p : body) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  PenetrationCount c;
  for (int i = 0; i < s.vertexCount(); ++i) {
    const Vec3f x = s.position(i);
    EXPECT_TRUE(x.allFinite());
    const bool inBox = (x.array() >= lo.array()).all() && (x.array() <= hi.array()).all();
    if (inBox && insideClosed(body, faces, x)) {
      ++c.inside;
    } else if (distances) {
      c.minDistance = std::min(c.minDistance, surfaceDistance(body, faces, x));
    }
  }
  return c;
}

TEST(BodyCollision, ClosestPointOnTriangleCoversEveryRegion) {
  const Vec3f a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  Vec3f w;
  EXPECT_TRUE(closestPointOnTriangle(Vec3f(0.2f, 0.3f, 0.5f), a, b, c, w)
                  .isApprox(Vec3f(0.2f, 0.3f, 0)));
  EXPECT_TRUE(w.isApprox(Vec3f(0.5f, 0.2f, 0.3f)));
  EXPECT_TRUE(closestPointOnTriangle(Vec3f(-1, -1, 1), a, b, c, w).isApprox(a));
  EXPECT_TRUE(closestPointOnTriangle(Vec3f(2, -0.5f, 0), a, b, c, w).isApprox(b));
  EXPECT_TRUE(closestPointOnTriangle(Vec3f(0.5f, -1, 0), a, b, c, w).isApprox(Vec3f(0.5f, 0, 0)));
  EXPECT_TRUE(closestPointOnTriangle(Vec3f(1, 1, 0), a, b, c, w).isApprox(Vec3f(0.5f, 0.5f, 0)));
  EXPECT_TRUE(w.isApprox(Vec3f(0, 0.5f, 0.5f)));
  EXPECT_TRUE(closestPointOnTriangle(Vec3f(-1, 0.5f, 0), a, b, c, w).isApprox(Vec3f(0, 0.5f, 0)));
}

/// A 0.48 m sheet (25 x 25 vertices at 2 cm) centred above the body's top at z = top.
TriMesh sheetAbove(float top) {
  return makeClothGrid(24, 24, 0.02f, Vec3f(-0.24f, -0.24f, top + 0.03f));
}

TEST(BodyCollision, SheetDroppedOnSphereNeverPenetratesForAllMaterials) {
  const float r = 0.15f;
  const TriMesh sphere = makeUvSphere(Vec3f::Zero(), r, 16, 32);
  for (const std::string material : {"soft", "middle", "hard"}) {
    SCOPED_TRACE(material);
    const ClothParams p = materialParams(material);
    ClothSolver s(ClothModel::fromMesh(sheetAbove(r), p.arealDensity()), p);
    BodyCollider body(sphere.faces, sphere.vertices);
    int inside = 0;
    for (int frame = 0; frame < 100; ++frame) {  // 10,000 steps
      s.advanceFrame(body);
      inside += countPenetrations(s, sphere.vertices, sphere.faces, false).inside;
    }
    EXPECT_EQ(inside, 0);
    const PenetrationCount end = countPenetrations(s, sphere.vertices, sphere.faces, true);
    EXPECT_EQ(end.inside, 0);
    EXPECT_GT(end.minDistance, 0.5f * body.params().thickness);
    EXPECT_LT(end.minDistance, 1.5f * body.params().thickness);  // resting on it
    // Draped and settled: the centre lies on the top, the kinetic energy has died down.
    EXPECT_NEAR(s.position(12 * 25 + 12).z(), r + body.params().thickness, 0.005f);
    EXPECT_LT(s.energy().kinetic, 1e-4);
    EXPECT_GT(body.contactCount(), 0);
  }
}

TEST(BodyCollision, SheetOnSweepingCapsuleNeverPenetratesForAllMaterials) {
  const float r = 0.08f, len = 0.3f;
  const TriMesh capsule = makeCapsuleX(r, len);
  const double pi = 3.14159265358979323846;
  for (const std::string material : {"soft", "middle", "hard"}) {
    SCOPED_TRACE(material);
    const ClothParams p = materialParams(material);
    ClothSolver s(ClothModel::fromMesh(sheetAbove(r), p.arealDensity()), p);
    BodyCollider body(capsule.faces, capsule.vertices);
    std::vector<Vec3f> moved = capsule.vertices;
    int inside = 0;
    for (int frame = 0; frame < 100; ++frame) {  // 10,000 steps
      // Sweeps sideways (y) by +-4 cm, period 1 s, and rocks about z by +-0.2 rad.
      const double t = (frame + 1) / 30.0;
      const float dy = static_cast<float>(0.04 * std::sin(2 * pi * t));
      const float ang = static_cast<float>(0.2 * std::sin(2 * pi * 0.5 * t));
      const Eigen::Matrix3f R = Eigen::AngleAxisf(ang, Vec3f::UnitZ()).toRotationMatrix();
      for (std::size_t j = 0; j < moved.size(); ++j) {
        moved[j] = R * capsule.vertices[j] + Vec3f(0, dy, 0);
      }
      body.setBodyPositions(moved);
      s.advanceFrame(body);
      inside += countPenetrations(s, moved, capsule.faces, false).inside;
    }
    EXPECT_EQ(inside, 0);
    const PenetrationCount end = countPenetrations(s, moved, capsule.faces, true);
    EXPECT_EQ(end.inside, 0);
    EXPECT_GT(end.minDistance, 0.5f * body.params().thickness);
    EXPECT_GT(body.contactCount(), 0);
  }
}

TEST(BodyCollision, FastRisingCapsuleLiftsTheCloth) {
  const float r = 0.08f, len = 0.3f;
  const TriMesh capsule = makeCapsuleX(r, len);
  const ClothParams p = materialParams("middle");
  ClothSolver s(ClothModel::fromMesh(sheetAbove(r), p.arealDensity()), p);
  BodyCollider body(capsule.faces, capsule.vertices);
  for (int frame = 0; frame < 30; ++frame) s.advanceFrame(body);  // comes to rest
  const float z0 = s.position(12 * 25 + 12).z();
  std::vector<Vec3f> moved = capsule.vertices;
  const float speed = 3.0f;  // m/s: 10 cm per frame, 1 mm per step
  int inside = 0;
  float rise = 0.0f;
  for (int frame = 0; frame < 10; ++frame) {
    rise = speed * (frame + 1) / 30.0f;
    for (std::size_t j = 0; j < moved.size(); ++j) {
      moved[j] = capsule.vertices[j] + Vec3f(0, 0, rise);
    }
    body.setBodyPositions(moved);
    s.advanceFrame(body);
    inside += countPenetrations(s, moved, capsule.faces, false).inside;
  }
  EXPECT_EQ(inside, 0);
  // The middle of the sheet rode up with the capsule (it cannot fall through it).
  EXPECT_GT(s.position(12 * 25 + 12).z(), z0 + rise - 0.01f);
  // 10 cm per frame, five times the search radius, yet no vertex had to search again: a
  // rigid translation costs nothing, the search runs in the frame translating with the
  // body's mean displacement (BodyCollision.cpp).
  EXPECT_EQ(body.researchesLastFrame(), 0);
}

TEST(BodyCollision, ResultsAreIdenticalForOneAndTwoThreads) {
  const TriMesh sphere = makeUvSphere(Vec3f::Zero(), 0.15f, 16, 32);
  const ClothParams p = materialParams("middle");
  auto run = [&](int threads) {
    tbb::task_arena arena(threads);
    std::vector<Vec3f> out;
    arena.execute([&] {
      ClothSolver s(ClothModel::fromMesh(sheetAbove(0.15f), p.arealDensity()), p);
      BodyCollider body(sphere.faces, sphere.vertices);
      for (int frame = 0; frame < 15; ++frame) s.advanceFrame(body);
      out = s.positions();
    });
    return out;
  };
  test::expectBitIdentical(run(1), run(2));
}

TEST(BodyCollision, LargeSheetOnAFineSphereStaysOutside) {
  // Cloth of 71 x 71 = 5041 vertices dropped over a sphere of 10,080 triangles (the size
  // of a body; its cost per frame is BM_ClothFrame_Sheet5kOnSphere10k in bench_cloth):
  // after 10 frames no vertex is inside, the sheet lies on the cap, its centre at the
  // collision thickness.
  const float r = 0.3f;
  const TriMesh sphere = makeUvSphere(Vec3f::Zero(), r, 72, 70);
  const ClothParams p = materialParams("middle");
  ClothSolver s(ClothModel::fromMesh(makeClothGrid(70, 70, 0.02f, Vec3f(-0.7f, -0.7f, 0.31f)),
                                     p.arealDensity()),
                p);
  BodyCollider body(sphere.faces, sphere.vertices);
  for (int frame = 0; frame < 10; ++frame) s.advanceFrame(body);
  EXPECT_GT(body.contactCount(), 100);
  int inside = 0, onCap = 0;
  for (int i = 0; i < s.vertexCount(); ++i) {
    const Vec3f x = s.position(i);
    ASSERT_TRUE(x.allFinite()) << i;
    const float d = x.norm() - r;  // a UV sphere's faces lie at most 0.3 mm inside r
    inside += d < -0.001f ? 1 : 0;
    if (std::hypot(x.x(), x.y()) < 0.1f) {
      ++onCap;  // draped over the top (folds starting: up to about 2x the thickness)
      EXPECT_GT(d, 0.5f * body.params().thickness) << i;
      EXPECT_LT(d, 3.0f * body.params().thickness) << i;
    }
  }
  EXPECT_EQ(inside, 0);
  EXPECT_GT(onCap, 50);
  EXPECT_NEAR(s.position(35 * 71 + 35).z(), r + body.params().thickness, 0.003f);
}

/// Distance of @p p from the surface of the capsule of radius @p r around the segment
/// (-len/2, 0, 0)-(len/2, 0, 0) moved by @p c (negative inside).
float capsuleDistance(const Vec3f& p, const Vec3f& c, float r, float len) {
  const Vec3f q = p - c;
  const float x = std::clamp(q.x(), -0.5f * len, 0.5f * len);
  return (q - Vec3f(x, 0, 0)).norm() - r;
}

TEST(BodyCollision, TwoPartsClosingOnASheetFromBothSidesKeepItBetweenThem) {
  // A sheet resting on a capsule while a second one (two parts: the mesh's two connected
  // components) closes on it from above at 3.3 cm per frame and stops with a 12 mm gap
  // between their surfaces: the sheet must end in the gap, at least the thickness from
  // both (12 mm > 2 x 4 mm), in every frame. A collider that caches one triangle per
  // vertex (the part the sheet rests on) lets the other capsule pass through.
  const float r = 0.05f, len = 0.3f, gap = 0.012f;
  const TriMesh one = makeCapsuleX(r, len);
  TriMesh both = one;
  appendMesh(both, one);
  const int nCap = static_cast<int>(one.vertices.size());
  const ClothParams p = materialParams("middle");
  ClothSolver s(ClothModel::fromMesh(makeClothGrid(15, 10, 0.02f, Vec3f(-0.15f, -0.1f, 0.0f)),
                                     p.arealDensity()),
                p);
  const float start = r + 0.1f, stop = r + 0.5f * gap;
  auto place = [&](float lowZ, float highZ) {
    std::vector<Vec3f> x = both.vertices;
    for (int j = 0; j < nCap; ++j) x[j] = one.vertices[j] + Vec3f(0, 0, -lowZ);
    for (int j = 0; j < nCap; ++j) x[nCap + j] = one.vertices[j] + Vec3f(0, 0, highZ);
    return x;
  };
  BodyCollider body(both.faces, place(stop, start));
  EXPECT_EQ(*std::max_element(body.faceParts().begin(), body.faceParts().end()), 1);
  const float thick = body.params().thickness;
  int inside = 0, tooClose = 0, checked = 0;
  for (int frame = 0; frame < 25; ++frame) {
    const float z = std::max(stop, start - 0.033f * std::max(0, frame - 4));  // lands first
    body.setBodyPositions(place(stop, z));
    s.advanceFrame(body);
    for (int i = 0; i < s.vertexCount(); ++i) {
      const Vec3f x = s.position(i);
      ASSERT_TRUE(x.allFinite());
      const float dl = capsuleDistance(x, Vec3f(0, 0, -stop), r, len);
      const float dh = capsuleDistance(x, Vec3f(0, 0, z), r, len);
      inside += (dl < 0.0f || dh < 0.0f) ? 1 : 0;
      if (std::abs(x.x()) < 0.5f * len && std::abs(x.y()) < 0.3f * r) {
        ++checked;  // a vertex in the gap: the thickness from both (discretisation aside)
        tooClose += (dl < 0.75f * thick || dh < 0.75f * thick) ? 1 : 0;
      }
    }
  }
  EXPECT_EQ(inside, 0);
  EXPECT_EQ(tooClose, 0);
  EXPECT_GT(checked, 100);
  EXPECT_GT(body.multiContactCount(), 10);  // vertices in the gap see both capsules
  EXPECT_EQ(body.pinchedLastFrame(), 0);
}

TEST(BodyCollision, WalkReachesTheClosestTriangleOfAConvexBody) {
  // On a convex body every local minimum of the distance is the global one: the walk from
  // any face must end where a brute-force search does (same distance), at any alpha.
  const TriMesh s0 = makeUvSphere(Vec3f(0, 0, 0), 0.3f, 40, 60);
  std::vector<Vec3f> s1 = s0.vertices;
  for (Vec3f& v : s1) v += Vec3f(0.03f, 0.02f, 0.0f);
  BodyCollider c(s0.faces, s0.vertices);
  c.setBodyPositions(s1);
  c.buildGrid();
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-0.45f, 0.45f);
  const int nf = static_cast<int>(s0.faces.size());
  int steps = 0;
  for (int k = 0; k < 500; ++k) {
    const Vec3f p(u(rng), u(rng), u(rng));
    const float alpha = 0.25f * (k % 5);
    Vec3f bary;
    float d2 = 0.0f;
    const int start = (k * 7919) % nf;
    const int t = c.walk(start, p, alpha, bary, d2);
    float best = 1e30f;
    for (int f = 0; f < nf; ++f) {
      const Vec3i& F = s0.faces[f];
      auto at = [&](int j) { return (1.0f - alpha) * s0.vertices[j] + alpha * s1[j]; };
      Vec3f b;
      best = std::min(best, (closestPointOnTriangle(p, at(F[0]), at(F[1]), at(F[2]), b) - p).squaredNorm());
    }
    EXPECT_NEAR(std::sqrt(d2), std::sqrt(best), 1e-5f) << "query " << k;
    steps += t != start;
  }
  EXPECT_GT(steps, 400);  // the walks did walk
}

TEST(BodyCollision, AVertexAtARidgeIsPushedAlongTheEdgesPseudoNormal) {
  // A cube; one cloth vertex 1 mm outside an edge along the bisector of its two faces and
  // moving into it: its closest feature is the edge, so it is pushed out along the edge's
  // pseudo-normal (the normalised sum of the two face normals) to the thickness, not
  // along one face's normal (the faces would then take turns pushing it sideways).
  TriMesh cube;
  cube.vertices = {Vec3f(-1, -1, -1), Vec3f(1, -1, -1), Vec3f(1, 1, -1), Vec3f(-1, 1, -1),
                   Vec3f(-1, -1, 1),  Vec3f(1, -1, 1),  Vec3f(1, 1, 1),  Vec3f(-1, 1, 1)};
  for (Vec3f& v : cube.vertices) v *= 0.1f;
  cube.faces = {Vec3i(0, 2, 1), Vec3i(0, 3, 2), Vec3i(4, 5, 6), Vec3i(4, 6, 7),
                Vec3i(0, 1, 5), Vec3i(0, 5, 4), Vec3i(2, 3, 7), Vec3i(2, 7, 6),
                Vec3i(1, 2, 6), Vec3i(1, 6, 5), Vec3i(0, 4, 7), Vec3i(0, 7, 3)};
  ClothParams p = materialParams("middle");
  p.gravity = 0.0f;
  p.damping = 0.0f;
  const Vec3f bisector = Vec3f(1, 0, 1).normalized();  // the edge x = z = 0.1
  const Vec3f onEdge(0.1f, 0.03f, 0.1f);
  ClothSolver s(ClothModel::fromElements({onEdge + 0.001f * bisector}, {p.vertexMassKg}, {}, {}), p);
  s.setVelocity(0, -0.1f * bisector);
  BodyCollider body(cube.faces, cube.vertices);
  s.advanceFrame(body);
  const Vec3f x = s.position(0);
  const float thick = body.params().thickness;
  EXPECT_NEAR((x - onEdge).dot(bisector), thick, 1e-5f);
  EXPECT_LT((x - onEdge - (x - onEdge).dot(bisector) * bisector).norm(), 1e-5f);
  EXPECT_NEAR(s.velocity(0).dot(bisector), 0.0f, 1e-6f);  // the inward velocity removed
}

TEST(ClothCcd, CubicRootsInTheUnitIntervalInOrder) {
  // (t - 0.2)(t - 0.5)(t - 0.9) = t^3 - 1.6 t^2 + 0.73 t - 0.09
  double r[3];
  ASSERT_EQ(cubicRootsInUnitInterval(-0.09, 0.73, -1.6, 1.0, r), 3);
  EXPECT_NEAR(r[0], 0.2, 1e-12);
  EXPECT_NEAR(r[1], 0.5, 1e-12);
  EXPECT_NEAR(r[2], 0.9, 1e-12);
  // (t + 1)(t - 2)(t - 0.25): only 0.25 inside.
  // = (t^2 - t - 2)(t - 0.25) = t^3 - 1.25 t^2 - 1.75 t + 0.5
  ASSERT_EQ(cubicRootsInUnitInterval(0.5, -1.75, -1.25, 1.0, r), 1);
  EXPECT_NEAR(r[0], 0.25, 1e-12);
  // Linear and constant cases.
  ASSERT_EQ(cubicRootsInUnitInterval(-0.3, 1.0, 0.0, 0.0, r), 1);
  EXPECT_NEAR(r[0], 0.3, 1e-12);
  EXPECT_EQ(cubicRootsInUnitInterval(1.0, 0.0, 0.0, 0.0, r), 0);
}

TEST(ClothCcd, FastVertexCannotTunnelThroughATriangle) {
  const Vec3f a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  // 10 cm in one step (300 m/s at dt = 0.33 ms): both end states are 5 cm from the
  // triangle, so a discrete proximity test at the start or end of the step sees nothing.
  const Vec3f p0(0.2f, 0.2f, 0.05f), p1(0.2f, 0.2f, -0.05f);
  const float eta = 0.001f;
  Vec3f w;
  EXPECT_GT((closestPointOnTriangle(p1, a, b, c, w) - p1).norm(), eta);
  EXPECT_GT((closestPointOnTriangle(p0, a, b, c, w) - p0).norm(), eta);
  CcdHit hit;
  ASSERT_TRUE(vertexTriangleImpact(p0, a, b, c, p1, a, b, c, eta, hit));
  EXPECT_NEAR(hit.t, 0.5, 1e-9);
  EXPECT_TRUE(hit.weights.isApprox(Vec3f(0.6f, 0.2f, 0.2f), 1e-5f));
  EXPECT_NEAR(std::abs(hit.normal.z()), 1.0f, 1e-6f);
  // Beside the triangle: coplanar at t = 0.5 but not inside it.
  EXPECT_FALSE(vertexTriangleImpact(p0 + Vec3f(1, 1, 0), a, b, c, p1 + Vec3f(1, 1, 0), a, b,
                                    c, eta, hit));
  // A moving triangle sweeping over a resting vertex (relative motion is what counts).
  const Vec3f up(0, 0, 0.08f), q(0.1f, 0.1f, 0.02f);
  ASSERT_TRUE(vertexTriangleImpact(q, a, b, c, q, a + up, b + up, c + up, eta, hit));
  EXPECT_NEAR(hit.t, 0.25, 1e-6);
  // Rotating triangle: a cubic with a root in the step.
  const Vec3f b1(std::cos(1.0f), 0, std::sin(1.0f));
  const Vec3f r(0.5f, 0.1f, 0.2f);
  ASSERT_TRUE(vertexTriangleImpact(r, a, b, c, r, a, b1, c, eta, hit));
  EXPECT_GT(hit.t, 0.0);
  EXPECT_LT(hit.t, 1.0);
}

TEST(ClothCcd, CrossingEdgesAreCaught) {
  const float eta = 0.001f;
  CcdHit hit;
  // Edge along x drops 10 cm through an edge along y.
  const Vec3f p0(-0.5f, 0, 0.05f), q0(0.5f, 0, 0.05f), dz(0, 0, -0.1f);
  const Vec3f r(0.1f, -0.5f, 0), s(0.1f, 0.5f, 0);
  ASSERT_TRUE(edgeEdgeImpact(p0, q0, r, s, p0 + dz, q0 + dz, r, s, eta, hit));
  EXPECT_NEAR(hit.t, 0.5, 1e-9);
  EXPECT_NEAR(hit.weights.x(), 0.6f, 1e-5f);
  EXPECT_NEAR(hit.weights.y(), 0.5f, 1e-5f);
  // Passing beyond the end of the other edge: no contact.
  const Vec3f shift(0, 2, 0);
  EXPECT_FALSE(edgeEdgeImpact(p0 + shift, q0 + shift, r, s, p0 + shift + dz, q0 + shift + dz,
                              r, s, eta, hit));
  // Segment closest points.
  float a, b;
  EXPECT_NEAR(segmentSegmentClosest(Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0.5f, -1, 1),
                                    Vec3f(0.5f, 1, 1), a, b),
              1.0f, 1e-6f);
  EXPECT_NEAR(a, 0.5f, 1e-6f);
  EXPECT_NEAR(b, 0.5f, 1e-6f);
}

TEST(ClothCcd, SolverVertexDoesNotTunnelThroughAPinnedTriangle) {
  // A pinned triangle at z = 0 and a free vertex 5 cm above it moving down at 300 m/s:
  // 10 cm in one step. Without CCD it ends 5 cm below; with it, above the triangle.
  ClothParams p;
  p.gravity = 0.0f;
  p.damping = 0.0f;
  auto make = [&] {
    return ClothSolver(
        ClothModel::fromElements({Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0),
                                  Vec3f(0.2f, 0.2f, 0.05f)},
                                 {0.001f, 0.001f, 0.001f, 0.001f}, {{0, 1}, {1, 2}, {2, 0}}, {},
                                 {Vec3i(0, 1, 2)}),
        p);
  };
  ClothSolver free = make(), guarded = make();
  for (ClothSolver* s : {&free, &guarded}) {
    for (int v = 0; v < 3; ++v) s->pin(v);
    s->setVelocity(3, Vec3f(0, 0, -300.0f));
  }
  free.step();
  EXPECT_LT(free.position(3).z(), -0.04f);  // tunnelled
  ClothLayerCollider ccd(guarded);
  guarded.step();
  ccd.afterStep(guarded, 0);
  EXPECT_GT(guarded.position(3).z(), 0.0f);
  EXPECT_NEAR(guarded.position(3).z(), ccd.params().eta, 1e-5f);
  EXPECT_GE(guarded.velocity(3).z(), -1e-3f);  // the inward velocity is gone
  EXPECT_EQ(guarded.position(0).z(), 0.0f);    // pinned vertices do not move
  EXPECT_EQ(ccd.hits(), 1);
}

/// Whether each vertex of the top layer lies farther from @p o than the bottom layer
/// along the ray from @p o through it; returns the number of violations.
int layerOrderViolations(const ClothSolver& s, int nBottomVerts, int nBottomFaces,
                         const Vec3f& o) {
  const std::vector<Vec3f> x = s.positions();
  const std::vector<Vec3i>& faces = s.model().faces();
  int bad = 0;
  for (int v = nBottomVerts; v < s.vertexCount(); ++v) {
    const Vec3f d = (x[v] - o).normalized();
    const float mine = (x[v] - o).norm();
    float nearest = 1e30f;
    for (int f = 0; f < nBottomFaces; ++f) {
      const Vec3f a = x[faces[f][0]], e1 = x[faces[f][1]] - a, e2 = x[faces[f][2]] - a;
      const Vec3f h = d.cross(e2);
      const float det = e1.dot(h);
      if (std::abs(det) < 1e-12f) continue;
      const Vec3f sv = o - a;
      const float u = sv.dot(h) / det;
      if (u < 0.0f || u > 1.0f) continue;
      const Vec3f q = sv.cross(e1);
      const float w = d.dot(q) / det;
      if (w < 0.0f || u + w > 1.0f) continue;
      const float t = e2.dot(q) / det;
      if (t > 0.0f) nearest = std::min(nearest, t);
    }
    if (nearest < 1e29f && mine <= nearest) ++bad;
  }
  return bad;
}

TEST(ClothCcd, TwoLayersOnASphereStayOrdered) {
  const float r = 0.15f;
  const TriMesh sphere = makeUvSphere(Vec3f::Zero(), r, 16, 32);
  const ClothParams p = materialParams("soft");
  // Bottom: a 0.36 m sheet just above the sphere; top: the same 1 cm higher, shifted by
  // half a cell so the vertices do not line up. One model holds both layers.
  TriMesh bottom = makeClothGrid(18, 18, 0.02f, Vec3f(-0.18f, -0.18f, r + 0.01f));
  const TriMesh top = makeClothGrid(18, 18, 0.02f, Vec3f(-0.17f, -0.17f, r + 0.02f));
  const int nb = static_cast<int>(bottom.vertices.size());
  const int nbf = static_cast<int>(bottom.faces.size());
  TriMesh both = bottom;
  both.normals.clear();
  for (const Vec3f& v : top.vertices) both.vertices.push_back(v);
  for (const Vec3i& f : top.faces) both.faces.push_back(f + Vec3i::Constant(nb));
  ClothSolver s(ClothModel::fromMesh(both, p.arealDensity()), p);
  BodyCollider body(sphere.faces, sphere.vertices);
  ClothLayerCollider layers(s);
  ClothHookPair<BodyCollider, ClothLayerCollider> hooks{body, layers};
  int violations = 0, inside = 0;
  for (int frame = 0; frame < 30; ++frame) {  // the top lands on the bottom in frame 2
    s.advanceFrame(hooks);
    if (frame % 5 == 4) {
      violations += layerOrderViolations(s, nb, nbf, Vec3f::Zero());
      inside += countPenetrations(s, sphere.vertices, sphere.faces, false).inside;
    }
  }
  EXPECT_EQ(violations, 0);
  EXPECT_EQ(inside, 0);
  EXPECT_GT(layers.hits(), 0);  // the layers did touch
  std::printf("layers: %ld CCD corrections, %ld steps unresolved after the passes\n",
              layers.hits(), layers.unresolvedSteps());
}

/// A tube around the x axis (axis from x = -length/2 to length/2), outward normals.
TriMesh tubeAlongX(float radius, float length, float edge) {
  TriMesh m = makeClothTube(radius, length, edge, -0.5f * length);
  for (Vec3f& p : m.vertices) p = Vec3f(p.z(), p.y(), -p.x());  // a rotation about y
  m.normals.clear();
  return m;
}

/// Inner tube (layer 0, "trousers") and outer tube (layer 1, "shirt") around a capsule.
struct TubeScene {
  TriMesh capsule = makeCapsuleX(0.08f, 0.3f);
  TriMesh both;
  int innerVertices = 0, innerFaces = 0;
  TubeScene() {
    const TriMesh inner = tubeAlongX(0.088f, 0.26f, 0.02f);
    const TriMesh outer = tubeAlongX(0.096f, 0.26f, 0.02f);
    both = inner;
    innerVertices = static_cast<int>(inner.vertices.size());
    innerFaces = static_cast<int>(inner.faces.size());
    for (const Vec3f& v : outer.vertices) both.vertices.push_back(v);
    for (const Vec3i& f : outer.faces) both.faces.push_back(f + Vec3i::Constant(innerVertices));
  }
  std::vector<int> layers() const {
    std::vector<int> l(both.vertices.size(), 1);
    std::fill(l.begin(), l.begin() + innerVertices, 0);
    return l;
  }
  /// The capsule of frame @p frame: sweeping sideways by +-4 cm and rocking by +-0.2 rad.
  std::vector<Vec3f> capsuleAt(int frame) const {
    const double pi = 3.14159265358979323846, t = frame / 30.0;
    const float dy = static_cast<float>(0.04 * std::sin(2 * pi * t));
    const float ang = static_cast<float>(0.2 * std::sin(2 * pi * 0.5 * t));
    const Eigen::Matrix3f R = Eigen::AngleAxisf(ang, Vec3f::UnitZ()).toRotationMatrix();
    std::vector<Vec3f> out(capsule.vertices.size());
    for (std::size_t j = 0; j < out.size(); ++j) out[j] = R * capsule.vertices[j] + Vec3f(0, dy, 0);
    return out;
  }
};

/// Outer-tube vertices that lie over the inner tube (closest inner point inside a triangle,
/// within 2 cm) but on the inner side of it (signed distance along that triangle's normal
/// <= 0); NaN positions count too.
int layerInversions(const ClothSolver& s, int innerVertices, int innerFaces) {
  const std::vector<Vec3f> x = s.positions();
  const std::vector<Vec3i>& faces = s.model().faces();
  int bad = 0;
  for (int v = innerVertices; v < s.vertexCount(); ++v) {
    if (!x[v].allFinite()) {
      ++bad;
      continue;
    }
    float best = 0.02f * 0.02f;
    int bt = -1;
    Vec3f bw, bq;
    for (int t = 0; t < innerFaces; ++t) {
      const Vec3i& f = faces[t];
      Vec3f w;
      const Vec3f q = closestPointOnTriangle(x[v], x[f[0]], x[f[1]], x[f[2]], w);
      const float d2 = (q - x[v]).squaredNorm();
      if (d2 < best) best = d2, bt = t, bw = w, bq = q;
    }
    if (bt < 0 || bw.minCoeff() < 1e-3f) continue;  // not over the inner tube
    const Vec3i& f = faces[bt];
    const Vec3f n = (x[f[1]] - x[f[0]]).cross(x[f[2]] - x[f[0]]);
    if ((x[v] - bq).dot(n) <= 0.0f) ++bad;
  }
  return bad;
}

TEST(ClothCcd, GarmentTubesOnAMovingCapsuleStayLayered) {
  // Two tubes of cloth (2 cm edges, 8 and 16 mm wider than the capsule) fall onto a capsule
  // that then sweeps and rocks for 60 frames (6000 steps), with body collision first and
  // then the layer CCD (layer order: the outer tube stays outside the inner one).
  const TubeScene sc;
  const ClothParams p = materialParams("middle");
  auto run = [&](bool ccd, int& inversions, long& hits) {
    ClothSolver s(ClothModel::fromMesh(sc.both, p.arealDensity()), p);
    BodyCollider body(sc.capsule.faces, sc.capsule.vertices);
    ClothCcdParams cp;
    cp.layerOrder = true;
    ClothLayerCollider layers(s, sc.layers(), cp);
    ClothHookPair<BodyCollider, ClothLayerCollider> hooks{body, layers};
    inversions = 0;
    for (int frame = 0; frame < 60; ++frame) {
      body.setBodyPositions(sc.capsuleAt(frame));
      if (ccd) s.advanceFrame(hooks);
      else s.advanceFrame(body);
      if (frame % 3 == 2) inversions += layerInversions(s, sc.innerVertices, sc.innerFaces);
    }
    for (int v = 0; v < s.vertexCount(); ++v) EXPECT_TRUE(s.position(v).allFinite()) << v;
    EXPECT_EQ(countPenetrations(s, sc.capsuleAt(59), sc.capsule.faces, false).inside, 0);
    hits = layers.hits();
    if (ccd) {
      std::printf("tubes: %ld CCD corrections, %ld steps unresolved, %ld searches\n",
                  layers.hits(), layers.unresolvedSteps(), layers.searches());
    }
  };
  int withCcd = 0, without = 0;
  long hits = 0, none = 0;
  run(true, withCcd, hits);
  run(false, without, none);
  EXPECT_EQ(withCcd, 0);
  EXPECT_GT(hits, 0);      // the layers did touch
  EXPECT_GT(without, 50);  // the control: without the CCD the outer tube sinks into the inner
  std::printf("outer vertices on the wrong side (summed over 20 checks): %d with CCD, %d without\n",
              withCcd, without);
}

/// A pinned 25 x 25 sheet (2 cm) at z = 0 (layer 0) and one free vertex above it (layer 1).
ClothSolver sheetAndVertex(const Vec3f& start) {
  ClothParams p;
  p.gravity = 0.0f;
  p.damping = 0.0f;
  const TriMesh sheet = makeClothGrid(24, 24, 0.02f, Vec3f(0, 0, 0));
  std::vector<Vec3f> x = sheet.vertices;
  x.push_back(start);
  std::vector<float> m(x.size(), 0.001f);
  std::vector<std::pair<int, int>> e;
  for (const Vec3i& f : sheet.faces) {
    for (int k = 0; k < 3; ++k) e.emplace_back(std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3]));
  }
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  std::vector<std::array<int, 2>> springs;
  for (const auto& pr : e) springs.push_back({pr.first, pr.second});
  ClothSolver s(ClothModel::fromElements(x, m, springs, {}, sheet.faces), p);
  for (int v = 0; v + 1 < s.vertexCount(); ++v) s.pin(v);
  return s;
}

/// The collider, and the lowest z the free (last) vertex had at the end of any step.
struct LowestOfLast {
  ClothLayerCollider& c;
  float lowest = 1e30f;
  long searches = 0, local = 0;
  void beginFrame(ClothSolver& s) { c.beginFrame(s); }
  void beforeStep(ClothSolver&, int) {}
  void afterStep(ClothSolver& s, int i) {
    c.afterStep(s, i);
    lowest = std::min(lowest, s.position(s.vertexCount() - 1).z());
  }
  void endFrame(ClothSolver& s) {
    c.endFrame(s);
    searches += c.frameStats().searches;
    local += c.frameStats().localSearches;
  }
};

TEST(ClothCcd, FastVerticesLeavingTheCachedPairsWithinAFrameCannotTunnel) {
  // Candidates are searched at the frame's start; a vertex far from the sheet then (30 cm:
  // no pairs) dives through it within the frame at 300 m/s (10 cm per step), and one 5 cm
  // above at 3 m/s (1 mm per step, through the sheet after 50 steps). Both must be caught
  // by the re-searches their motion triggers, and end resting eta above the sheet.
  struct Case {
    float z0, speed;
  };
  for (const Case c : {Case{0.30f, 300.0f}, Case{0.05f, 3.0f}}) {
    SCOPED_TRACE(c.speed);
    ClothSolver s = sheetAndVertex(Vec3f(0.211f, 0.237f, c.z0));
    const int v = s.vertexCount() - 1;
    s.setVelocity(v, Vec3f(0, 0, -c.speed));
    ClothLayerCollider layers(s);  // components: the sheet, the vertex
    LowestOfLast hooks{layers};
    s.advanceFrame(hooks);
    s.advanceFrame(hooks);
    EXPECT_EQ(layers.layers()[v], 1);
    EXPECT_GT(hooks.lowest, 0.0f);
    EXPECT_NEAR(s.position(v).z(), layers.params().eta, 1e-4f);
    EXPECT_GE(s.velocity(v).z(), -1e-3f);
    EXPECT_GE(layers.hits(), 1);
    EXPECT_GT(hooks.searches + hooks.local, 2);  // more than the frames' own searches
    // Without the collider the same motion goes through.
    ClothSolver free = sheetAndVertex(Vec3f(0.211f, 0.237f, c.z0));
    free.setVelocity(v, Vec3f(0, 0, -c.speed));
    free.advanceFrame();
    EXPECT_LT(free.position(v).z(), -0.01f);
  }
}

/// The collider, checking its cache by brute force after every 25th step.
struct VerifiedLayers {
  ClothLayerCollider& c;
  long missing = 0, checks = 0, local = 0, searches = 0;
  void beginFrame(ClothSolver& s) { c.beginFrame(s); }
  void beforeStep(ClothSolver&, int) {}
  void afterStep(ClothSolver& s, int i) {
    c.afterStep(s, i);
    if (i % 25 == 24) missing += c.verifyCache(), ++checks;
  }
  void endFrame(ClothSolver& s) {
    c.endFrame(s);
    local += c.frameStats().localSearches;
    searches += c.frameStats().searches;
  }
};

TEST(ClothCcd, CachedPairsCoverEveryPairWithinReach) {
  // The invariant behind the per-frame cache, checked by brute force over all primitive
  // pairs while the tubes fall and the capsule moves: every pair closer than
  // eta + r_P + r_Q in the reference configuration is cached, after full and after local
  // (per-vertex) re-searches alike.
  const TubeScene sc;
  const ClothParams p = materialParams("middle");
  ClothSolver s(ClothModel::fromMesh(sc.both, p.arealDensity()), p);
  BodyCollider body(sc.capsule.faces, sc.capsule.vertices);
  ClothCcdParams cp;
  cp.layerOrder = true;
  ClothLayerCollider layers(s, sc.layers(), cp);
  VerifiedLayers verified{layers};
  ClothHookPair<BodyCollider, VerifiedLayers> hooks{body, verified};
  for (int frame = 0; frame < 8; ++frame) {
    body.setBodyPositions(sc.capsuleAt(frame));
    s.advanceFrame(hooks);
  }
  EXPECT_EQ(verified.missing, 0);
  EXPECT_EQ(verified.checks, 32);
  EXPECT_GT(verified.local, 0);     // per-vertex re-searches happened
  EXPECT_GE(verified.searches, 2);  // and full ones
  std::printf("cache checks: %ld, local re-searches %ld, full searches %ld\n", verified.checks,
              verified.local, verified.searches);
}

TEST(ClothCcd, LayerCollisionIsIdenticalForOneAndTwoThreads) {
  const TubeScene sc;
  const ClothParams p = materialParams("middle");
  auto run = [&](int threads) {
    tbb::task_arena arena(threads);
    std::vector<Vec3f> out;
    long hits = 0;
    arena.execute([&] {
      ClothSolver s(ClothModel::fromMesh(sc.both, p.arealDensity()), p);
      BodyCollider body(sc.capsule.faces, sc.capsule.vertices);
      ClothCcdParams cp;
      cp.layerOrder = true;
      ClothLayerCollider layers(s, sc.layers(), cp);
      ClothHookPair<BodyCollider, ClothLayerCollider> hooks{body, layers};
      for (int frame = 0; frame < 12; ++frame) {
        body.setBodyPositions(sc.capsuleAt(frame));
        s.advanceFrame(hooks);
      }
      out = s.positions();
      hits = layers.hits();
    });
    EXPECT_GT(hits, 0);
    return out;
  };
  test::expectBitIdentical(run(1), run(2));
}

}  // namespace
}  // namespace simulcap
