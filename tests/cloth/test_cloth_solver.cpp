// Dynamics of the mass-spring cloth (libcore/cloth/ClothSolver.h) against analytic
// predictions: a spring's period, the three damping readings' decay, the stretch of a
// hanging sheet, a folded strip's return to its (signed) rest angle, long-run stability
// of the hard material at the paper's dt, thread-count independence, NaN reporting, and
// the hooks the capture stage needs (pins, F_m, velocity save/restore, per-step hooks).

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "base/Error.h"
#include "cloth/ClothForces.h"
#include "cloth/ClothShapes.h"
#include "cloth/ClothSolver.h"

namespace simulcap {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// The paper's constants (material "middle", dt 0.33 ms, damping F = -0.1 v).
ClothParams paperParams(const std::string& material = "middle") {
  return ClothParams::forMaterial(material);
}

/// No damping, no gravity.
ClothParams freeParams() {
  ClothParams p = paperParams();
  p.damping = 0.0f;
  p.gravity = 0.0f;
  return p;
}

TEST(ClothSolver, SingleSpringOscillatesWithTheAnalyticPeriod) {
  // Two masses m joined by one spring of rest length L, stretched by delta and released.
  // Each end feels F_s = k dx with dx = (l - L)/2, so with l = x1 - x0:
  //   m x0'' = +k (l - L)/2,   m x1'' = -k (l - L)/2   =>   l'' = -(k/m)(l - L),
  // a harmonic oscillation with omega^2 = k/m, T = 2 pi sqrt(m/k) = 7.025 ms for k = 800,
  // m = 1 g (a reading with dx = l - L would give T/sqrt(2)). Symplectic Euler maps the
  // oscillator exactly onto a rotation by theta per step, cos(theta) = 1 - (omega dt)^2/2,
  // so the simulated period is T_d = 2 pi dt / theta (0.36 % shorter at dt = 0.33 ms).
  const float k = 800.0f, m = 0.001f, L = 0.02f, delta = 0.001f;
  ClothParams p = freeParams();
  p.stretchK = k;
  ClothSolver s(ClothModel::fromElements({Vec3f(0, 0, 0), Vec3f(L, 0, 0)}, {m, m}, {{0, 1}}, {}),
                p);
  s.setPosition(1, Vec3f(L + delta, 0, 0));
  const double dt = p.dt;
  std::vector<double> crossings;  // upward zero crossings of l - L, s
  double prev = delta;
  for (int n = 1; n <= 6000; ++n) {
    s.step();
    const double y = double(s.position(1).x()) - double(s.position(0).x()) - L;
    if (prev < 0.0 && y >= 0.0) crossings.push_back((n - 1 + prev / (prev - y)) * dt);
    prev = y;
  }
  ASSERT_GT(crossings.size(), 100u);
  const double measured = (crossings.back() - crossings.front()) / (crossings.size() - 1);
  const double omega = std::sqrt(double(k) / m);
  const double continuous = 2 * kPi / omega;
  const double discrete = 2 * kPi * dt / std::acos(1.0 - 0.5 * (omega * dt) * (omega * dt));
  EXPECT_NEAR(measured, discrete, 1e-4 * discrete);
  EXPECT_NEAR(measured, continuous, 0.01 * continuous);
  // Momentum: the centre of mass stays at L/2 + delta/2.
  EXPECT_NEAR(0.5 * (s.position(0).x() + s.position(1).x()), 0.5 * (L + delta), 1e-7);
}

TEST(ClothSolver, EachDampingReadingDecaysAtItsPredictedRate) {
  // One free vertex moving at v0, no other force. Per step:
  //   force:    v <- v + dt (-c_i v) / m_i, c_i = c m_i / m_ref  =>  factor 1 - c dt / m_ref
  //             (continuous rate c / m_ref = 100 / s, for any vertex mass);
  //   linear:   factor 1 - c dt  (rate c = 0.1 / s);
  //   per_step: factor 1 - c.
  struct Case {
    DampingMode mode;
    float c;
    int steps;
    double rate;  // continuous decay rate, 1/s
  };
  const ClothParams base = freeParams();
  for (const Case& k : {Case{DampingMode::kForce, 0.1f, 300, 0.1 / base.vertexMassKg},
                        Case{DampingMode::kLinear, 0.1f, 3000, 0.1},
                        Case{DampingMode::kPerStep, 0.1f, 60, -std::log(0.9) / base.dt}}) {
    for (float massScale : {1.0f, 3.0f}) {
      ClothParams p = base;
      p.dampingMode = k.mode;
      p.damping = k.c;
      ClothSolver s(
          ClothModel::fromElements({Vec3f(0, 0, 0)}, {massScale * p.vertexMassKg}, {}, {}), p);
      s.setVelocity(0, Vec3f(1.0f, -0.5f, 0.0f));
      double factor = 0.0;
      switch (k.mode) {
        case DampingMode::kForce:
          factor = 1.0 - double(float(k.c * p.dt / p.vertexMassKg));
          break;
        case DampingMode::kLinear:
          factor = 1.0 - double(float(k.c * p.dt));
          break;
        case DampingMode::kPerStep:
          factor = 1.0 - double(k.c);
          break;
      }
      double x = 0.0, v = 1.0;
      for (int n = 0; n < k.steps; ++n) {
        s.step();
        v *= factor;
        x += v * p.dt;
      }
      const std::string what =
          std::string(dampingModeName(k.mode)) + " mass x" + std::to_string(massScale);
      // Float rounding of the per-step factor (1 - c dt is 1 - 3.3e-5 for "linear") is the
      // only difference from the exact discrete decay.
      EXPECT_NEAR(s.velocity(0).x(), v, 3e-3 * v) << what;
      EXPECT_NEAR(s.velocity(0).y(), -0.5 * v, 3e-3 * v) << what;
      EXPECT_NEAR(s.position(0).x(), x, 3e-3 * x) << what;
      const double measuredRate = -std::log(s.velocity(0).x()) / (k.steps * p.dt);
      EXPECT_NEAR(measuredRate, k.rate, 0.03 * k.rate) << what;
    }
  }
}

/// The hanging-sheet check below, for any integrator.
void checkHangingSheet(const ClothParams& p);

TEST(ClothSolver, HangingSheetSettlesToThePredictedStretch) {
  checkHangingSheet(paperParams("middle"));
}

TEST(ClothSolver, HangingSheetSettlesToThePredictedStretchWithXpbd) {
  // The second integrator through the same solver API (pins, advanceFrame): two sweeps
  // per substep remove XPBD's one-sweep stretch bias (ClothXpbd.h).
  ClothParams p = paperParams("middle");
  p.integrator = ClothIntegrator::kXpbd;
  p.xpbdIterations = 2;
  checkHangingSheet(p);
}

void checkHangingSheet(const ClothParams& p) {
  // A sheet of nu x nv squares (h = 2 cm, one diagonal each) hangs in a vertical plane from
  // its pinned top row. At rest the springs crossing the cut below row j carry the weight
  // W_j of all vertices below it. Per square, with vertical strain e_v and sideways strain
  // e_h (small strains): a vertical spring stretches by e_v h and pulls with (k/2) e_v h; a
  // 45 degree diagonal (length sqrt(2) h) stretches by (e_v + e_h) h / sqrt(2), so its
  // vertical and horizontal pulls are (k/2) (e_v + e_h) h / 2; a horizontal one pulls with
  // (k/2) e_h h. The free sides carry no sideways stress: e_h + (e_v + e_h)/2 = 0, so
  // e_h = -e_v / 3 (the lattice's Poisson ratio). With nu + 1 verticals and nu diagonals:
  //   W_j = (k/2) e_v h (nu + 1 + nu (1 - 1/3)/2)  =>  e_v = 2 W_j / (k h (nu + 1 + nu/3)),
  // and without sideways freedom (e_h = 0, the pinned top row) e_v = 2 W_j / (k h (nu + 1 +
  // nu/2)). Far from the top (Saint-Venant) the first holds; the bottom row's total drop
  // lies between the two.
  const int nu = 10, nv = 30;
  const float h = 0.02f;
  const TriMesh mesh = makeClothGrid(nu, nv, h, Vec3f::Zero(), Vec3f::UnitX(), -Vec3f::UnitZ());
  ClothSolver s(ClothModel::fromMesh(mesh, p.arealDensity()), p);
  for (int i = 0; i <= nu; ++i) s.pin(i);
  for (int n = 0; n < 60; ++n) s.advanceFrame();  // 2 s
  // At rest up to float rounding: positions 0.6 m from the origin round to 6e-8 m, which
  // the stiff springs turn into a velocity noise of about 1e-4 m/s.
  float vmax = 0.0f;
  for (int i = 0; i < s.vertexCount(); ++i) vmax = std::max(vmax, s.velocity(i).norm());
  EXPECT_LT(vmax, 1e-3f);

  const auto& mass = s.model().masses();
  auto row = [&](int j, int i) { return j * (nu + 1) + i; };
  std::vector<double> free(nv), clamped(nv);
  double dropFree = 0.0, dropClamped = 0.0;
  for (int j = 0; j < nv; ++j) {
    double below = 0.0;
    for (int jj = j + 1; jj <= nv; ++jj) {
      for (int i = 0; i <= nu; ++i) below += mass[row(jj, i)];
    }
    free[j] = 2.0 * p.gravity * below / (p.stretchK * h * (nu + 1 + nu / 3.0));
    clamped[j] = 2.0 * p.gravity * below / (p.stretchK * h * (nu + 1 + nu / 2.0));
    dropFree += free[j] * h;
    dropClamped += clamped[j] * h;
  }
  // Band strain along the middle column, away from the clamped top and the free bottom.
  for (int j : {nv / 3, nv / 2, 2 * nv / 3}) {
    const double l = (s.position(row(j + 1, nu / 2)) - s.position(row(j, nu / 2))).norm();
    EXPECT_NEAR((l - h) / h, free[j], 0.03 * free[j]) << "band " << j;
  }
  double drop = 0.0;
  for (int i = 0; i <= nu; ++i) {
    drop += (mesh.vertices[row(nv, i)].z() - s.position(row(nv, i)).z()) / (nu + 1);
  }
  EXPECT_GT(drop, dropClamped);
  EXPECT_LT(drop, dropFree);
  EXPECT_GT(dropClamped, 0.005);
  // The sheet stays in its plane (no torsion force at a flat rest).
  for (int i = 0; i < s.vertexCount(); ++i) EXPECT_NEAR(s.position(i).y(), 0.0f, 1e-6f);
}

/// Two triangles on the edge (0, 0, 0) - (2 cm, 0, 0): wing 2 in the plane z = 0, wing 3
/// rotated about the edge by @p fold (positive = convex, the signed dihedral angle).
Vec3f wing3(float fold) {
  return Vec3f(0.011f, -0.017f * std::cos(fold), -0.017f * std::sin(fold));
}
TriMesh foldedStrip(float fold) {
  TriMesh m;
  m.vertices = {Vec3f(0, 0, 0), Vec3f(0.02f, 0, 0), Vec3f(0.009f, 0.017f, 0), wing3(fold)};
  m.faces = {Vec3i(0, 1, 2), Vec3i(1, 0, 3)};
  return m;
}

TEST(ClothSolver, FoldedStripReturnsToItsSignedRestAngle) {
  const float deg = static_cast<float>(kPi / 180.0);
  struct Case {
    float rest, start;
  };
  // Flat rests, and non-flat rests of both signs started across the flat state (where an
  // unsigned angle would pull towards the mirrored fold).
  for (const Case& c : {Case{0.0f, 30 * deg}, Case{0.0f, -30 * deg}, Case{60 * deg, 0.0f},
                        Case{60 * deg, -30 * deg}, Case{60 * deg, 100 * deg},
                        Case{-60 * deg, 30 * deg}, Case{-60 * deg, -120 * deg}}) {
    ClothParams p = paperParams("middle");
    p.gravity = 0.0f;
    const ClothModel model = ClothModel::fromMesh(foldedStrip(c.rest), p.arealDensity());
    ASSERT_EQ(model.torsionSprings().size(), 1);
    EXPECT_NEAR(model.torsionSprings().restAngle[0], c.rest, 1e-5f);
    ClothSolver s(model, p);
    s.setPosition(3, wing3(c.start));
    const auto angle = [&] {
      return dihedralAngle(s.position(0), s.position(1), s.position(2), s.position(3));
    };
    EXPECT_NEAR(angle(), c.start, 1e-5f);
    for (int n = 0; n < 30; ++n) s.advanceFrame();  // 1 s
    EXPECT_NEAR(angle(), c.rest, 1e-3f) << "rest " << c.rest / deg << " start " << c.start / deg;
  }
}

TEST(ClothSolver, AllMaterialsStayStableAtThePapersStep) {
  // A 21 x 21 sheet at 2 cm released horizontally from its pinned first row swings down and
  // folds: 10,000 steps of 0.33 ms with no NaN and no energy gain (the only energy source
  // is gravity, the pinned row does no work). With the light "linear" damping (0.1 / s)
  // symplectic Euler keeps the energy bounded.
  for (const char* material : {"hard", "middle", "soft"}) {
    for (DampingMode mode : {DampingMode::kForce, DampingMode::kLinear}) {
      ClothParams p = paperParams(material);
      p.dampingMode = mode;
      const int n = 20;
      ClothSolver s(ClothModel::fromMesh(makeClothGrid(n, n, 0.02f), p.arealDensity()), p);
      for (int i = 0; i <= n; ++i) s.pin(i);
      const double scale = s.model().totalMass() * p.gravity * 0.4;  // J
      const double e0 = s.energy().total();
      double emax = e0;
      for (int step = 0; step < 10000; ++step) {
        ASSERT_NO_THROW(s.step()) << material << " step " << step;
        if (step % 50 == 49) emax = std::max(emax, s.energy().total());
      }
      const ClothEnergy e = s.energy();
      const std::string what = std::string(material) + " " + dampingModeName(mode);
      EXPECT_LT(emax - e0, (mode == DampingMode::kForce ? 1e-3 : 2e-2) * scale) << what;
      EXPECT_LT(e.total(), e0) << what;
      // It hangs down (3.3 s at F = -0.1 v: slowly, terminal speed m g / c ~ 0.1 m/s).
      double zMean = 0.0;
      for (int i = 0; i < s.vertexCount(); ++i) zMean += s.position(i).z() / s.vertexCount();
      EXPECT_LT(zMean, -0.05) << what;
    }
  }
}

TEST(ClothSolver, OneAndTwoThreadsGiveIdenticalResults) {
  auto run = [](int threads) {
    tbb::task_arena arena(threads);
    ClothState out;
    arena.execute([&] {
      const int n = 40;
      const ClothParams p = paperParams("hard");
      ClothSolver s(ClothModel::fromMesh(makeClothGrid(n, n, 0.02f), p.arealDensity()), p);
      for (int i = 0; i <= n; ++i) s.pin(i);
      s.pinTo(n / 2, Vec3f(0.4f, 0.05f, 0.1f));
      for (int i = 0; i < s.vertexCount(); i += 7) s.setExternalForce(i, Vec3f(0.001f, 0, 0.002f));
      for (int f = 0; f < 3; ++f) s.advanceFrame();
      out = s.state();
    });
    return out;
  };
  const ClothState a = run(1), b = run(2);
  ASSERT_EQ(a.x.size(), b.x.size());
  EXPECT_EQ(std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(Vec4f)), 0);
  EXPECT_EQ(std::memcmp(a.v.data(), b.v.data(), a.v.size() * sizeof(Vec4f)), 0);
}

TEST(ClothSolver, NonFiniteStateStopsTheRunNamingFrameStepAndVertex) {
  const ClothParams p = paperParams();
  const ClothModel model = ClothModel::fromMesh(makeClothGrid(6, 6, 0.02f), p.arealDensity());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  {
    ClothSolver s(model, p);
    s.advanceFrame();
    s.advanceFrame();
    s.setExternalForce(17, Vec3f(0, nan, 0));
    try {
      s.advanceFrame();
      ADD_FAILURE() << "no ClothDivergedError";
    } catch (const ClothDivergedError& e) {
      EXPECT_EQ(e.vertex(), 17);
      EXPECT_EQ(e.frame(), 2);
      EXPECT_EQ(e.step(), 0);
      const std::string what = e.what();
      EXPECT_NE(what.find("frame 2, step 0 of 100"), std::string::npos) << what;
      EXPECT_NE(what.find("vertex 17"), std::string::npos) << what;
      EXPECT_NE(what.find("external force"), std::string::npos) << what;
    }
  }
  {
    ClothSolver s(model, p);
    s.setPosition(23, Vec3f(0, std::numeric_limits<float>::infinity(), 0));
    try {
      s.step();
      ADD_FAILURE() << "no ClothDivergedError";
    } catch (const ClothDivergedError& e) {
      EXPECT_EQ(e.vertex(), 23);
      EXPECT_EQ(e.frame(), -1);
      EXPECT_NE(std::string(e.what()).find("vertex 23 entered the step"), std::string::npos)
          << e.what();
    }
  }
  {
    // A step far beyond the stability limit of the hard material blows up; the run stops
    // at the first non-finite value instead of carrying NaN on.
    ClothParams big = paperParams("hard");
    big.dt = 0.01f;
    ClothSolver s(model, big);
    s.setVelocity(10, Vec3f(0, 0, 1));
    try {
      for (int f = 0; f < 50; ++f) s.advanceFrame();
      ADD_FAILURE() << "no ClothDivergedError";
    } catch (const ClothDivergedError& e) {
      EXPECT_GE(e.vertex(), 0);
      EXPECT_NE(std::string(e.what()).find("diverged"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("\"hard\""), std::string::npos) << e.what();
    }
  }
}

/// Records the hook calls of one frame.
struct RecordingHooks {
  int begins = 0, ends = 0;
  std::vector<int> before, after;
  std::vector<float> alpha;
  std::vector<Vec3f> tracked;  // position of vertex `watch` after each step
  std::vector<Vec3f> started;  // its position at the start of each step
  int watch = 0;
  void beginFrame(ClothSolver&) { ++begins; }
  void beforeStep(ClothSolver&, int s) { before.push_back(s); }
  void afterStep(ClothSolver& solver, int s) {
    after.push_back(s);
    alpha.push_back(solver.bodyAlpha(s));
    tracked.push_back(solver.position(watch));
    started.push_back(toVec3(solver.previousPositions()[watch]));
  }
  void endFrame(ClothSolver&) { ++ends; }
};

TEST(ClothSolver, PinsHooksAndKinematicTargets) {
  const ClothParams p = paperParams();
  const TriMesh mesh = makeClothGrid(4, 4, 0.02f);
  ClothSolver s(ClothModel::fromMesh(mesh, p.arealDensity()), p);
  s.pin(0);
  const Vec3f start = s.position(4), target = start + Vec3f(0.01f, 0.0f, 0.02f);
  s.pinTo(4, target);
  RecordingHooks hooks;
  hooks.watch = 4;
  s.advanceFrame(hooks);
  EXPECT_EQ(hooks.begins, 1);
  EXPECT_EQ(hooks.ends, 1);
  ASSERT_EQ(hooks.after.size(), 100u);
  for (int i = 0; i < 100; ++i) {
    EXPECT_EQ(hooks.before[i], i);
    EXPECT_EQ(hooks.after[i], i);
    EXPECT_FLOAT_EQ(hooks.alpha[i], (i + 1) / 100.0f);
    const Vec3f expected = start + (target - start) * ((i + 1) / 100.0f);
    EXPECT_LT((hooks.tracked[i] - expected).norm(), 1e-6f) << "step " << i;
    EXPECT_EQ(hooks.started[i], i == 0 ? start : hooks.tracked[i - 1]) << "step " << i;
  }
  EXPECT_EQ(s.position(4), target);              // exactly there after the frame
  EXPECT_EQ(s.position(0), mesh.vertices[0]);    // fixed pin untouched
  EXPECT_NE(s.position(24), mesh.vertices[24]);  // free vertices moved
  s.advanceFrame();
  EXPECT_EQ(s.position(4), target);  // and then stays fixed
  EXPECT_EQ(s.velocity(4), Vec3f::Zero());
  s.unpin(0);
  const float z0 = s.position(0).z();
  for (int f = 0; f < 5; ++f) s.advanceFrame();
  EXPECT_LT(s.position(0).z(), z0);  // released: it falls
  EXPECT_EQ(s.framesDone(), 7);
  EXPECT_EQ(s.stepsDone(), 700);
  // Two hook sets run in order.
  RecordingHooks first, second;
  ClothHookPair<RecordingHooks, RecordingHooks> both{first, second};
  s.advanceFrame(both);
  EXPECT_EQ(first.after.size(), 100u);
  EXPECT_EQ(second.after.size(), 100u);
  EXPECT_EQ(second.begins, 1);
}

TEST(ClothSolver, ExternalForceGravityAndVelocitySnapshots) {
  ClothParams p = freeParams();
  {
    // F_m = 1 mN on 1 g: 1 m/s^2; scaled by 0.5 (psi): 0.5 m/s^2.
    ClothSolver s(ClothModel::fromElements({Vec3f(0, 0, 0), Vec3f(1, 0, 0)},
                                           {p.vertexMassKg, p.vertexMassKg}, {}, {}),
                  p);
    s.setExternalForces({Vec3f(0.001f, 0, 0), Vec3f(0, 0.001f, 0)});
    s.scaleExternalForces({1.0f, 0.5f});
    s.advanceFrame();
    const double t = 100 * p.dt;
    EXPECT_NEAR(s.velocity(0).x(), t, 1e-6);
    EXPECT_NEAR(s.velocity(1).y(), 0.5 * t, 1e-6);
    s.clearExternalForces();
    s.advanceFrame();
    EXPECT_NEAR(s.velocity(0).x(), t, 1e-6);
  }
  {
    // Gravity along a given direction (the inverse floor normal).
    p.gravity = 9.81f;
    ClothSolver s(ClothModel::fromElements({Vec3f(0, 0, 0)}, {p.vertexMassKg}, {}, {}), p);
    s.setGravityDirection(Vec3f(0, -2, 2));
    s.advanceFrame();
    const double v = 100 * p.dt * 9.81 / std::sqrt(2.0);
    EXPECT_NEAR(s.velocity(0).y(), -v, 1e-4);
    EXPECT_NEAR(s.velocity(0).z(), v, 1e-4);
    EXPECT_THROW(s.setGravityDirection(Vec3f::Zero()), std::invalid_argument);
  }
  {
    // Depth fitting (Sec. 4.2.2): simulate, save v, fit with F_m, restore: the fitted
    // positions stay, the fitting leaves no extra velocity, and the next frame runs as if
    // the fit had only moved the cloth. Checked against copies of the state taken here,
    // not against the snapshot itself.
    const ClothParams q = paperParams();
    const TriMesh grid = makeClothGrid(6, 6, 0.02f);
    ClothSolver s(ClothModel::fromMesh(grid, q.arealDensity()), q);
    s.pin(0);
    s.advanceFrame();
    const std::vector<Vec4f> vBefore = s.state().v;
    const std::vector<Vec3f> before = s.positions();
    const VelocitySnapshot saved = s.saveVelocities();
    for (int i = 0; i < s.vertexCount(); ++i) s.setExternalForce(i, Vec3f(0, 0, 0.02f));
    s.advanceFrame();
    s.clearExternalForces();
    const std::vector<Vec3f> fitted = s.positions();
    EXPECT_GT((fitted[30] - before[30]).norm(), 1e-3f);
    // The fitting did accelerate the cloth (restoring has something to undo) ...
    double vChange = 0;
    for (int i = 0; i < s.vertexCount(); ++i)
      vChange = std::max(vChange, double((s.state().v[i] - vBefore[i]).norm()));
    EXPECT_GT(vChange, 0.01);
    s.restoreVelocities(saved);
    // ... and afterwards every velocity is the one before the fit, every position the fit's.
    for (int i = 0; i < s.vertexCount(); ++i) {
      EXPECT_EQ(s.velocity(i), toVec3(vBefore[i])) << i;
      EXPECT_EQ(s.position(i), fitted[i]) << i;
    }
    // The next frame equals a solver started at the fitted positions with the old velocities.
    ClothSolver t(ClothModel::fromMesh(grid, q.arealDensity()), q);
    t.pin(0);
    for (int i = 0; i < t.vertexCount(); ++i) {
      t.setPosition(i, fitted[i]);
      t.setVelocity(i, toVec3(vBefore[i]));
    }
    s.advanceFrame();
    t.advanceFrame();
    for (int i = 0; i < s.vertexCount(); ++i) EXPECT_EQ(s.position(i), t.position(i)) << i;
  }
}

TEST(ClothSolver, RejectsBadParameters) {
  const ClothModel m = ClothModel::fromElements({Vec3f(0, 0, 0)}, {0.001f}, {}, {});
  ClothParams p;
  p.dt = 0.0f;
  EXPECT_THROW(ClothSolver s(m, p), UsageError);
  p = ClothParams();
  p.integrator = ClothIntegrator::kXpbd;
  p.xpbdSubsteps = 0;
  EXPECT_THROW(ClothSolver s(m, p), UsageError);
}

}  // namespace
}  // namespace simulcap
