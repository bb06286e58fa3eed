// Self-collision of the cloth-cloth CCD (libcore/cloth/ClothCcd.h, ClothLayerCollider with
// ClothCcdParams::selfCollision): pairs within one connected mesh, at least selfRings edges
// apart. A sleeve of a single mesh pushed by a moving capsule (the arm) against the side
// panel it is joined to must not pass through it (control run with self-collision off
// does); the cache invariant holds with the pairs within a layer included; results are
// identical for one and two threads.

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "cloth/BodyCollision.h"
#include "cloth/ClothCcd.h"
#include "cloth/ClothShapes.h"
#include "cloth/ClothSolver.h"

#include "ClothTestShapes.h"
#include "Expect.h"

namespace simulcap {
namespace {

using test::makeCapsuleX;

constexpr double kPi = 3.14159265358979323846;

/// One connected sheet, extruded along x from a cross-section curve in the (y, z) plane:
/// a flat side panel (z = 0, y from -w to w), a strip folding back up over it from its
/// edge y = w, and a sleeve: an open circle of radius R about the axis (y, z) = (0, R + g)
/// (g = the gap between the sleeve's bottom and the panel), a slit of 60 degrees where it
/// meets the strip. The panel's two long edges are pinned (the one at y = w is the fold:
/// it holds the strip and the sleeve). A capsule (the arm) inside the sleeve moves down
/// and pushes the sleeve's bottom against the panel. The sleeve's bottom is ~15 edges from
/// the panel below it in the mesh graph: today's layer collider sees one layer, no pair.
struct SleeveScene {
  static constexpr float kEdge = 0.02f, kLength = 0.24f, kHalfWidth = 0.14f;
  static constexpr float kRadius = 0.06f, kGap = 0.012f, kArmRadius = 0.048f;
  static constexpr float kPush = 0.06f;  ///< how far the arm moves down, m
  static constexpr int kPushFrames = 30;
  TriMesh mesh, arm;
  int columns = 0;      ///< curve samples (vertices per row along x)
  int panelEnd = 0;     ///< curve samples 0 .. panelEnd are the panel
  int sleeveBegin = 0;  ///< curve samples sleeveBegin .. columns - 1 are the sleeve
  std::vector<int> pins;

  SleeveScene() {
    std::vector<Vec3f> curve;  // (0, y, z)
    auto line = [&](const Vec3f& a, const Vec3f& b, bool first) {
      const int n = std::max(1, static_cast<int>(std::lround((b - a).norm() / kEdge)));
      for (int i = first ? 0 : 1; i <= n; ++i) curve.push_back(a + (b - a) * (float(i) / n));
    };
    const Vec3f axis(0.0f, 0.0f, kRadius + kGap);
    auto onCircle = [&](double a) {
      return Vec3f(axis + Vec3f(0.0f, float(kRadius * std::cos(a)), float(kRadius * std::sin(a))));
    };
    const double a0 = kPi / 6.0, sweep = 2.0 * kPi - kPi / 3.0;  // counter-clockwise, 300 degrees
    line(Vec3f(0, -kHalfWidth, 0), Vec3f(0, kHalfWidth, 0), true);
    panelEnd = static_cast<int>(curve.size()) - 1;
    line(Vec3f(0, kHalfWidth, 0), onCircle(a0), false);
    sleeveBegin = static_cast<int>(curve.size()) - 1;
    const int nArc = static_cast<int>(std::lround(std::abs(sweep) * kRadius / kEdge));
    for (int i = 1; i <= nArc; ++i) curve.push_back(onCircle(a0 + sweep * i / nArc));
    columns = static_cast<int>(curve.size());
    const int rows = static_cast<int>(std::lround(kLength / kEdge)) + 1;
    for (int j = 0; j < rows; ++j) {
      for (const Vec3f& c : curve) mesh.vertices.push_back(c + Vec3f(-0.5f * kLength + j * kEdge, 0, 0));
    }
    for (int j = 0; j + 1 < rows; ++j) {
      for (int i = 0; i + 1 < columns; ++i) {
        const int a = j * columns + i, b = a + 1, c = a + columns + 1, d = a + columns;
        if ((i + j) % 2 == 0) {
          mesh.faces.emplace_back(a, b, c), mesh.faces.emplace_back(a, c, d);
        } else {
          mesh.faces.emplace_back(a, b, d), mesh.faces.emplace_back(b, c, d);
        }
      }
    }
    for (int j = 0; j < rows; ++j) pins.push_back(j * columns), pins.push_back(j * columns + panelEnd);
    arm = makeCapsuleX(kArmRadius, kLength + 0.1f);
  }
  int curveIndex(int v) const { return v % columns; }
  bool isSleeve(int v) const { return curveIndex(v) >= sleeveBegin; }
  bool isPanelFace(const Vec3i& f) const {
    return curveIndex(f[0]) <= panelEnd && curveIndex(f[1]) <= panelEnd && curveIndex(f[2]) <= panelEnd;
  }
  /// The arm of frame @p frame: from the sleeve's axis down by kPush over kPushFrames.
  std::vector<Vec3f> armAt(int frame) const {
    const float down = kPush * std::min(1.0f, static_cast<float>(frame) / kPushFrames);
    std::vector<Vec3f> out(arm.vertices.size());
    for (std::size_t j = 0; j < out.size(); ++j) {
      out[j] = arm.vertices[j] + Vec3f(0.0f, 0.0f, kRadius + kGap - down);
    }
    return out;
  }
  ClothParams params() const {
    ClothParams p = ClothParams::forMaterial("middle");
    p.gravity = 0.0f;  // only the arm moves the cloth
    return p;
  }
  ClothSolver solver() const {
    const ClothParams p = params();
    ClothSolver s(ClothModel::fromMesh(mesh, p.arealDensity(), "sleeve+panel"), p);
    for (int v : pins) s.pin(v);
    return s;
  }
};

/// Sleeve vertices over the panel (closest panel point inside a panel triangle, within
/// 2 cm) on its far side: the panel's faces point away from the sleeve (-z at the start),
/// so a sleeve vertex that crossed has (x - q) . n > 0. NaN positions count too.
int sleeveVerticesThroughThePanel(const SleeveScene& sc, const ClothSolver& s) {
  const std::vector<Vec3f> x = s.positions();
  const std::vector<Vec3i>& faces = s.model().faces();
  int bad = 0;
  for (int v = 0; v < s.vertexCount(); ++v) {
    if (!sc.isSleeve(v)) continue;
    if (!x[v].allFinite()) {
      ++bad;
      continue;
    }
    float best = 0.02f * 0.02f;
    int bt = -1;
    Vec3f bw, bq;
    for (int t = 0; t < static_cast<int>(faces.size()); ++t) {
      const Vec3i& f = faces[t];
      if (!sc.isPanelFace(f)) continue;
      Vec3f w;
      const Vec3f q = closestPointOnTriangle(x[v], x[f[0]], x[f[1]], x[f[2]], w);
      const float d2 = (q - x[v]).squaredNorm();
      if (d2 < best) best = d2, bt = t, bw = w, bq = q;
    }
    if (bt < 0 || bw.minCoeff() < 1e-3f) continue;  // not over the panel
    const Vec3i& f = faces[bt];
    const Vec3f n = (x[f[1]] - x[f[0]]).cross(x[f[2]] - x[f[0]]);
    if ((x[v] - bq).dot(n) >= 0.0f) ++bad;
  }
  return bad;
}


/// Sleeve vertices whose path over the step (previousPositions() to the positions) went
/// through a panel triangle (itself moving linearly): a coplanarity at a time the vertex is
/// inside the triangle (the CCD kernel with a 1 um tolerance) and the vertex on the other
/// side of the triangle's plane at the step's end than at its start. Brute force over the
/// pairs whose swept boxes overlap.
int sleeveCrossingsInTheStep(const SleeveScene& sc, const ClothSolver& s) {
  const std::vector<Vec4f>& x0 = s.previousPositions();
  const std::vector<Vec4f>& x1 = s.state().x;
  const std::vector<Vec3i>& faces = s.model().faces();
  auto side = [&](const std::vector<Vec4f>& x, const Vec3i& f, int v) {
    return toVec3(x[f[1]] - x[f[0]]).cross(toVec3(x[f[2]] - x[f[0]])).dot(toVec3(x[v] - x[f[0]]));
  };
  std::vector<int> sleeve;
  std::vector<Vec4f> lo, hi;
  for (int v = 0; v < s.vertexCount(); ++v) {
    if (!sc.isSleeve(v)) continue;
    sleeve.push_back(v);
    lo.push_back(x0[v].cwiseMin(x1[v]));
    hi.push_back(x0[v].cwiseMax(x1[v]));
  }
  int crossings = 0;
  for (const Vec3i& f : faces) {
    if (!sc.isPanelFace(f)) continue;
    Vec4f tlo = x0[f[0]], thi = x0[f[0]];
    for (int k = 0; k < 3; ++k) {
      tlo = tlo.cwiseMin(x0[f[k]]).cwiseMin(x1[f[k]]);
      thi = thi.cwiseMax(x0[f[k]]).cwiseMax(x1[f[k]]);
    }
    for (std::size_t i = 0; i < sleeve.size(); ++i) {
      if ((lo[i].head<3>().array() > thi.head<3>().array()).any() ||
          (hi[i].head<3>().array() < tlo.head<3>().array()).any()) {
        continue;
      }
      const int v = sleeve[i];
      CcdHit h;
      if (vertexTriangleImpact(toVec3(x0[v]), toVec3(x0[f[0]]), toVec3(x0[f[1]]), toVec3(x0[f[2]]),
                               toVec3(x1[v]), toVec3(x1[f[0]]), toVec3(x1[f[1]]), toVec3(x1[f[2]]),
                               1e-6f, h) &&
          (side(x0, f, v) > 0.0f) != (side(x1, f, v) > 0.0f)) {
        ++crossings;
      }
    }
  }
  return crossings;
}

/// The collider, counting the sleeve's crossings through the panel after every step and
/// the largest number of cached pairs within the layer.
struct CountedSleeve {
  const SleeveScene& sc;
  ClothLayerCollider& c;
  long crossings = 0, maxSelfCandidates = 0;
  void beginFrame(ClothSolver& s) { c.beginFrame(s); }
  void beforeStep(ClothSolver&, int) {}
  void afterStep(ClothSolver& s, int i) {
    c.afterStep(s, i);
    crossings += sleeveCrossingsInTheStep(sc, s);
    maxSelfCandidates = std::max(maxSelfCandidates, c.frameStats().selfCandidates);
  }
  void endFrame(ClothSolver& s) { c.endFrame(s); }
};

TEST(ClothCcdSelf, SleevePushedAgainstThePanelOfTheSameMeshDoesNotPassThrough) {
  // The arm pushes the sleeve's bottom 4.8 cm into the panel below it (30 frames, then 10
  // at rest); the panel, pinned along its two long edges, holds against it. One connected
  // mesh: the layer collider of today's code (pairs between layers only) has nothing to test.
  const SleeveScene sc;
  {
    const ClothSolver s = sc.solver();
    const std::vector<int> layers = ClothLayerCollider::componentLayers(s.model());
    ASSERT_EQ(*std::max_element(layers.begin(), layers.end()), 0);  // one layer
    ASSERT_EQ(sleeveVerticesThroughThePanel(sc, s), 0);
    const Vec3i& f = s.model().faces()[0];  // the panel's faces point down, away from the sleeve
    ASSERT_LT((s.position(f[1]) - s.position(f[0])).cross(s.position(f[2]) - s.position(f[0])).z(), 0.0f);
  }
  struct Run {
    int through = 0;  ///< sleeve vertices on the panel's far side, summed over the frames
    long crossings = 0, hits = 0, unresolved = 0, maxSelfCandidates = 0;
  };
  auto run = [&](bool self) {
    ClothSolver s = sc.solver();
    BodyCollider arm(sc.arm.faces, sc.armAt(0));
    ClothCcdParams cp;  // self-collision on by default
    if (!self) cp.selfCollision = false;
    ClothLayerCollider ccd(s, cp);  // layers = connected components: one
    CountedSleeve counted{sc, ccd};
    ClothHookPair<BodyCollider, CountedSleeve> hooks{arm, counted};
    Run r;
    for (int frame = 1; frame <= SleeveScene::kPushFrames + 10; ++frame) {
      arm.setBodyPositions(sc.armAt(frame));
      s.advanceFrame(hooks);
      r.through += sleeveVerticesThroughThePanel(sc, s);
    }
    for (int v = 0; v < s.vertexCount(); ++v) EXPECT_TRUE(s.position(v).allFinite()) << v;
    r.crossings = counted.crossings;
    r.hits = ccd.hits();
    r.unresolved = ccd.unresolvedSteps();
    r.maxSelfCandidates = counted.maxSelfCandidates;
    std::printf("self-collision %s: %d sleeve vertices through the panel (summed over %d frames), "
                "%ld crossings in steps, %ld CCD corrections, %ld steps unresolved, up to %ld "
                "pairs within the layer\n",
                self ? "on " : "off", r.through, SleeveScene::kPushFrames + 10, r.crossings,
                r.hits, r.unresolved, r.maxSelfCandidates);
    return r;
  };
  const Run on = run(true), off = run(false);
  EXPECT_EQ(on.through, 0);
  EXPECT_EQ(on.crossings, 0);
  EXPECT_GT(on.hits, 0);  // the sleeve did touch the panel
  EXPECT_GT(on.maxSelfCandidates, 0);
  // The control: without self-collision the sleeve goes through the panel.
  EXPECT_GT(off.through, 50);
  EXPECT_GT(off.crossings, 50);
  EXPECT_EQ(off.hits, 0);
  EXPECT_EQ(off.maxSelfCandidates, 0);
}

/// The collider, checking its cache by brute force after every 25th step.
struct VerifiedLayers {
  ClothLayerCollider& c;
  long missing = 0, checks = 0, local = 0, regrids = 0, searches = 0, maxSelfCandidates = 0;
  void beginFrame(ClothSolver& s) { c.beginFrame(s); }
  void beforeStep(ClothSolver&, int) {}
  void afterStep(ClothSolver& s, int i) {
    c.afterStep(s, i);
    if (i % 25 == 24) missing += c.verifyCache(), ++checks;
    maxSelfCandidates = std::max(maxSelfCandidates, c.frameStats().selfCandidates);
  }
  void endFrame(ClothSolver& s) {
    c.endFrame(s);
    local += c.frameStats().localSearches;
    regrids += c.frameStats().regrids;
    searches += c.frameStats().searches;
  }
};

TEST(ClothCcdSelf, CachedPairsCoverEveryPairWithinReachWithTheSelfPairs) {
  // The cache invariant (every pair closer than eta + r_P + r_Q in the reference
  // configuration is cached), by brute force over all primitive pairs including those
  // within the layer, while the arm pushes the sleeve into the panel three times as fast
  // as above (reaches left: local re-searches, and grids rebuilt past the budget).
  const SleeveScene sc;
  ClothSolver s = sc.solver();
  BodyCollider arm(sc.arm.faces, sc.armAt(0));
  ClothLayerCollider ccd(s);
  ASSERT_TRUE(ccd.params().selfCollision);  // the default
  VerifiedLayers verified{ccd};
  ClothHookPair<BodyCollider, VerifiedLayers> hooks{arm, verified};
  for (int frame = 1; frame <= 12; ++frame) {
    arm.setBodyPositions(sc.armAt(3 * frame));
    s.advanceFrame(hooks);
  }
  EXPECT_EQ(verified.missing, 0);
  EXPECT_EQ(verified.checks, 48);
  EXPECT_GT(verified.maxSelfCandidates, 0);
  EXPECT_GT(verified.local, 0);
  std::printf("cache checks: %ld, local re-searches %ld (%ld rebuilt the grids), full searches "
              "%ld, up to %ld pairs within the layer\n",
              verified.checks, verified.local, verified.regrids, verified.searches,
              verified.maxSelfCandidates);
}

TEST(ClothCcdSelf, SelfCollisionIsIdenticalForOneAndTwoThreads) {
  const SleeveScene sc;
  auto run = [&](int threads) {
    tbb::task_arena arena(threads);
    std::vector<Vec3f> out;
    long hits = 0, pairs = 0;
    arena.execute([&] {
      ClothSolver s = sc.solver();
      BodyCollider arm(sc.arm.faces, sc.armAt(0));
      ClothLayerCollider ccd(s);
      ClothHookPair<BodyCollider, ClothLayerCollider> hooks{arm, ccd};
      for (int frame = 1; frame <= 20; ++frame) {
        arm.setBodyPositions(sc.armAt(2 * frame));
        s.advanceFrame(hooks);
        pairs = std::max(pairs, ccd.frameStats().vtCandidates + ccd.frameStats().eeCandidates);
      }
      out = s.positions();
      hits = ccd.hits();
    });
    EXPECT_GT(hits, 0);
    EXPECT_GT(pairs, 1024);  // more than one chunk of the parallel filter pass
    return out;
  };
  test::expectBitIdentical(run(1), run(2));
}

// ---------------------------------------------------------------------------------------
// Hysteresis (ClothCcdParams::hysteresis): pairs are detected within eta / hysteresis and
// separated to eta.

/// Two 19 x 19 sheets (2 cm, 722 vertices, material soft) above a sphere of radius 0.15 m,
/// the top one 1 cm above the bottom one and shifted by half a cell; they land on the
/// sphere and on each other within two frames. The two components are the two layers.
struct StackScene {
  static constexpr float kRadius = 0.15f;
  TriMesh sphere = makeUvSphere(Vec3f::Zero(), kRadius, 16, 32);
  TriMesh both;
  int bottomVertices = 0, bottomFaces = 0;
  StackScene() {
    both = makeClothGrid(18, 18, 0.02f, Vec3f(-0.18f, -0.18f, kRadius + 0.01f));
    const TriMesh top = makeClothGrid(18, 18, 0.02f, Vec3f(-0.17f, -0.17f, kRadius + 0.02f));
    bottomVertices = static_cast<int>(both.vertices.size());
    bottomFaces = static_cast<int>(both.faces.size());
    both.normals.clear();
    for (const Vec3f& v : top.vertices) both.vertices.push_back(v);
    for (const Vec3i& f : top.faces) both.faces.push_back(f + Vec3i::Constant(bottomVertices));
  }
  ClothParams params() const {
    return ClothParams::forMaterial("soft");
  }
  /// Top vertices not farther from the sphere's centre than the bottom sheet along the ray
  /// through them (the top sheet fell through the bottom one).
  int topBelowBottom(const ClothSolver& s) const {
    const std::vector<Vec3f> x = s.positions();
    const std::vector<Vec3i>& faces = s.model().faces();
    int bad = 0;
    for (int v = bottomVertices; v < s.vertexCount(); ++v) {
      const Vec3f d = x[v].normalized();
      float nearest = 1e30f;
      for (int t = 0; t < bottomFaces; ++t) {
        const Vec3f a = x[faces[t][0]], e1 = x[faces[t][1]] - a, e2 = x[faces[t][2]] - a;
        const Vec3f h = d.cross(e2);
        const float det = e1.dot(h);
        if (std::abs(det) < 1e-12f) continue;
        const float u = (-a).dot(h) / det;
        const Vec3f q = (-a).cross(e1);
        const float w = d.dot(q) / det;
        if (u < 0.0f || w < 0.0f || u + w > 1.0f) continue;
        const float tr = e2.dot(q) / det;
        if (tr > 0.0f) nearest = std::min(nearest, tr);
      }
      if (nearest < 1e29f && x[v].norm() <= nearest) ++bad;
    }
    return bad;
  }
  /// The smallest distance of a top vertex to the bottom sheet (brute force).
  float closestTopToBottom(const ClothSolver& s) const {
    const std::vector<Vec3f> x = s.positions();
    const std::vector<Vec3i>& faces = s.model().faces();
    float best = 1e30f;
    for (int v = bottomVertices; v < s.vertexCount(); ++v) {
      for (int t = 0; t < bottomFaces; ++t) {
        const Vec3i& f = faces[t];
        Vec3f w;
        best = std::min(best, (closestPointOnTriangle(x[v], x[f[0]], x[f[1]], x[f[2]], w) - x[v]).norm());
      }
    }
    return best;
  }
};

TEST(ClothCcdHysteresis, RestingStackNeedsFarFewerExactTestsThanAResponseAtEta) {
  // The top sheet rests on the bottom one on the sphere (frames 20-39 counted). Responding
  // to exactly the detection distance (hysteresis 1) leaves every resolved pair on the
  // threshold: it is detected again in the next steps, goes through the exact test and is
  // corrected again. Responding to 1.5 times the detection distance (the default) leaves it
  // strictly outside: the filters skip it until it moved that far again.
  const StackScene sc;
  const ClothParams p = sc.params();
  struct Run {
    double exactPerStep = 0, cubicPerStep = 0, boundPerStep = 0, hitsPerStep = 0;
    long unresolved = 0;
    int below = 0;
    float closest = 0;
  };
  auto run = [&](float hysteresis) {
    ClothSolver s(ClothModel::fromMesh(sc.both, p.arealDensity()), p);
    BodyCollider body(sc.sphere.faces, sc.sphere.vertices);
    ClothCcdParams cp;
    cp.hysteresis = hysteresis;
    ClothLayerCollider layers(s, cp);
    ClothHookPair<BodyCollider, ClothLayerCollider> hooks{body, layers};
    Run r;
    long exact = 0, cubic = 0, bound = 0, hits = 0, steps = 0;
    for (int frame = 0; frame < 40; ++frame) {
      s.advanceFrame(hooks);
      if (frame % 5 == 4) r.below += sc.topBelowBottom(s);
      if (frame < 20) continue;
      const ClothCcdStats& st = layers.frameStats();
      cubic += st.narrowTests;
      exact += st.narrowTests + st.proximityTests;
      bound += st.boundTests;
      hits += st.hits;
      steps += p.stepsPerFrame;
    }
    r.exactPerStep = static_cast<double>(exact) / steps;
    r.cubicPerStep = static_cast<double>(cubic) / steps;
    r.boundPerStep = static_cast<double>(bound) / steps;
    r.hitsPerStep = static_cast<double>(hits) / steps;
    r.unresolved = layers.unresolvedSteps();
    r.closest = sc.closestTopToBottom(s);
    std::printf("hysteresis %.1f (detection %.2f mm, response to %.1f mm): per resting step "
                "%.1f pairs to the exact tests (%.1f cubics), %.0f past the distance bound, "
                "%.2f corrections; %ld steps unresolved; closest top vertex %.2f mm\n",
                hysteresis, 1e3 * layers.detectionDistance(), 1e3 * cp.eta, r.exactPerStep,
                r.cubicPerStep, r.boundPerStep, r.hitsPerStep, r.unresolved, 1e3 * r.closest);
    return r;
  };
  const Run atEta = run(1.0f), hysteresis = run(ClothCcdParams{}.hysteresis);
  EXPECT_GE(ClothCcdParams{}.hysteresis, 1.5f);
  EXPECT_EQ(atEta.below, 0);
  EXPECT_EQ(hysteresis.below, 0);
  EXPECT_GT(hysteresis.hitsPerStep, 0.0);  // the sheets do rest on each other
  EXPECT_LE(3.0 * hysteresis.exactPerStep, atEta.exactPerStep);
  EXPECT_LE(3.0 * hysteresis.hitsPerStep, atEta.hitsPerStep);
  EXPECT_LT(hysteresis.boundPerStep, atEta.boundPerStep);
  EXPECT_LE(hysteresis.unresolved, 2);
  // Resting pairs stay outside the detection distance (brute force at the end).
  EXPECT_GE(hysteresis.closest, ClothCcdParams{}.eta / ClothCcdParams{}.hysteresis - 1e-5f);
}

/// A pinned 25 x 25 sheet (2 cm) at z = 0 and one free vertex (the last) above it, no
/// gravity or damping.
ClothSolver sheetAndVertex(const Vec3f& start) {
  ClothParams p;
  p.gravity = 0.0f;
  p.damping = 0.0f;
  const TriMesh sheet = makeClothGrid(24, 24, 0.02f, Vec3f(0, 0, 0));
  std::vector<Vec3f> x = sheet.vertices;
  x.push_back(start);
  std::vector<std::array<int, 2>> springs;  // every edge once
  for (const Vec3i& f : sheet.faces) {
    for (int k = 0; k < 3; ++k) {
      springs.push_back({std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3])});
    }
  }
  std::sort(springs.begin(), springs.end());
  springs.erase(std::unique(springs.begin(), springs.end()), springs.end());
  ClothSolver s(ClothModel::fromElements(x, std::vector<float>(x.size(), 0.001f), springs, {},
                                         sheet.faces),
                p);
  for (int v = 0; v + 1 < s.vertexCount(); ++v) s.pin(v);
  return s;
}

/// The collider, and the lowest z of the free (last) vertex at the end of any step.
struct LowestOfLast {
  ClothLayerCollider& c;
  float lowest = 1e30f;
  void beginFrame(ClothSolver& s) { c.beginFrame(s); }
  void beforeStep(ClothSolver&, int) {}
  void afterStep(ClothSolver& s, int i) {
    c.afterStep(s, i);
    lowest = std::min(lowest, s.position(s.vertexCount() - 1).z());
  }
  void endFrame(ClothSolver& s) { c.endFrame(s); }
};

TEST(ClothCcdHysteresis, ApproachingVertexIsStoppedOutsideTheDetectionDistance) {
  // A vertex 1 cm above a pinned sheet drifts down at 5 cm/s (17 um per step) without
  // crossing it: caught by proximity when it ends a step within the detection distance,
  // put at eta, its approaching velocity removed; it never ends a step closer.
  for (const float hysteresis : {1.0f, 1.5f, 2.0f}) {
    SCOPED_TRACE(hysteresis);
    ClothSolver s = sheetAndVertex(Vec3f(0.211f, 0.237f, 0.01f));
    const int v = s.vertexCount() - 1;
    s.setVelocity(v, Vec3f(0, 0, -0.05f));
    ClothCcdParams cp;
    cp.hysteresis = hysteresis;
    ClothLayerCollider layers(s, cp);  // components: the sheet, the vertex
    LowestOfLast hooks{layers};
    long proximity = 0;
    for (int frame = 0; frame < 10; ++frame) {
      s.advanceFrame(hooks);
      proximity += layers.frameStats().proximityHits;
    }
    EXPECT_NEAR(layers.detectionDistance(), cp.eta / hysteresis, 1e-9f);
    EXPECT_GE(hooks.lowest, layers.detectionDistance() - 1e-6f);
    EXPECT_NEAR(s.position(v).z(), cp.eta, 1e-5f);
    EXPECT_GE(s.velocity(v).z(), -1e-4f);
    EXPECT_EQ(layers.hits(), 1);
    EXPECT_EQ(proximity, 1);
  }
}

}  // namespace
}  // namespace simulcap
