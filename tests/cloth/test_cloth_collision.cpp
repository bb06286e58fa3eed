// Collision handling of the mass-spring cloth (libcore/cloth/BodyCollision.h,
// ClothCcd.h): the closest-point kernel, a sheet dropped on a sphere and on a moving capsule
// with zero penetrating vertices over 10,000 steps for the three materials, a fast body
// pushing the cloth, thread-count independence, and the continuous (Provot 1997) tests.

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "cloth/BodyCollision.h"
#include "cloth/ClothCcd.h"
#include "cloth/ClothShapes.h"
#include "cloth/ClothSolver.h"

namespace simulcap {
namespace {

ClothParams materialParams(const std::string& material) {
  ClothParams p;
  p.material = material;
  if (material == "soft") p.stretchK = 300.0f, p.torsionW = 0.01f;
  if (material == "hard") p.stretchK = 1300.0f, p.torsionW = 0.1f;
  return p;
}

/// A capsule of radius @p r around the x axis, cylinder length @p len, centred at 0: a UV
/// sphere whose halves x > 0 and x < 0 are moved apart by len (a closed mesh).
TriMesh makeCapsuleX(float r, float len) {
  TriMesh m = makeUvSphere(Vec3f::Zero(), r, 16, 32);
  for (Vec3f& p : m.vertices) {
    if (p.x() > 1e-6f) p.x() += 0.5f * len;
    if (p.x() < -1e-6f) p.x() -= 0.5f * len;
  }
  return m;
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
  EXPECT_GT(body.researchesLastFrame(), -1);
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
  const std::vector<Vec3f> a = run(1), b = run(2);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(std::memcmp(a[i].data(), b[i].data(), sizeof(float) * 3), 0) << i;
  }
}

/// Times the collider's hook calls.
struct TimedBody {
  BodyCollider& b;
  double seconds = 0.0;
  void beginFrame(ClothSolver& s) {
    const auto t0 = std::chrono::steady_clock::now();
    b.beginFrame(s);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  void beforeStep(ClothSolver&, int) {}
  void afterStep(ClothSolver& s, int i) {
    const auto t0 = std::chrono::steady_clock::now();
    b.afterStep(s, i);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  void endFrame(ClothSolver&) {}
};

TEST(BodyCollision, CostPerFrameOfALargeCase) {
  // Cloth of 71 x 71 = 5041 vertices on a sphere of 10,080 triangles (diagnostic figure).
  const TriMesh sphere = makeUvSphere(Vec3f::Zero(), 0.3f, 72, 70);
  const ClothParams p = materialParams("middle");
  ClothSolver s(ClothModel::fromMesh(makeClothGrid(70, 70, 0.02f, Vec3f(-0.7f, -0.7f, 0.31f)),
                                     p.arealDensity()),
                p);
  BodyCollider body(sphere.faces, sphere.vertices);
  TimedBody timed{body};
  for (int frame = 0; frame < 10; ++frame) s.advanceFrame(timed);
  std::printf("body collision: %zu faces, %d cloth vertices: %.2f ms per frame\n",
              sphere.faces.size(), s.vertexCount(), 1e3 * timed.seconds / 10);
  EXPECT_GT(body.contactCount(), 0);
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
  ClothSelfCollider ccd(guarded);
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
  ClothSelfCollider layers(s);
  ClothHookPair<BodyCollider, ClothSelfCollider> hooks{body, layers};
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

}  // namespace
}  // namespace simulcap
