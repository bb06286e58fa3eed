// The XPBD integrator (libcore/cloth/ClothXpbd.h), a second scheme for ground truth,
// against analytic predictions and against the symplectic-Euler ClothSolver: the
// constraint projections against the ClothForces.h formulas, free fall, a single spring's
// period (XPBD with one sweep per substep is backward Euler for a linear spring: its
// period and decay are known exactly), the hanging sheet's stretch, a folded strip's
// return to its signed rest angle, the damping readings, pins and kinematic targets,
// position-projecting hooks, stability of the hard material at the paper's dt and at
// whole-frame steps, thread-count independence and NaN detection. Its cost per frame is
// measured by tests/bench/bench_cloth.cpp (BM_XpbdFrame_Sheet5k).

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <set>
#include <string>

#include "base/Error.h"
#include "cloth/ClothForces.h"
#include "cloth/ClothShapes.h"
#include "cloth/ClothSolver.h"
#include "cloth/ClothXpbd.h"
#include "config/Config.h"

namespace simulcap {
namespace {

constexpr double kPi = 3.14159265358979323846;
using Vec3d = Eigen::Vector3d;

/// The paper's constants (dt 0.33 ms, damping F = -0.1 v), integrator XPBD.
ClothParams xpbdParams(const std::string& material = "middle") {
  ClothParams p = ClothParams::forMaterial(material);
  p.integrator = ClothIntegrator::kXpbd;
  return p;
}

/// One 1/30 s step per frame with @p substeps substeps (XPBD's large steps).
ClothParams frameStepParams(const std::string& material, int substeps) {
  ClothParams p = xpbdParams(material);
  p.dt = 1.0f / 30.0f;
  p.stepsPerFrame = 1;
  p.xpbdSubsteps = substeps;
  return p;
}

/// A minimal driver, the way ClothSolver is meant to call the stepper: its own state, pins
/// as inverse mass 0, gravity along -z.
struct XpbdSim {
  ClothModel model;
  ClothParams params;
  XpbdClothStepper stepper;
  ClothState state;
  std::vector<float> invMass;
  Vec4f gravity;

  XpbdSim(ClothModel m, const ClothParams& p)
      : model(std::move(m)),
        params(p),
        stepper(model, p),
        invMass(XpbdClothStepper::inverseMasses(model)),
        gravity(0.0f, 0.0f, -p.gravity, 0.0f) {
    const int n = model.vertexCount();
    for (int i = 0; i < n; ++i) state.x.push_back(toVec4(model.restPositions()[i]));
    state.v.assign(n, Vec4f::Zero());
    state.fExt.assign(n, Vec4f::Zero());
  }
  int size() const { return model.vertexCount(); }
  Vec3f x(int i) const { return toVec3(state.x[i]); }
  Vec3f v(int i) const { return toVec3(state.v[i]); }
  void pin(int i) {
    invMass[i] = 0.0f;
    state.v[i] = Vec4f::Zero();
  }
  /// One step of params.dt; false if the stepper reported a non-finite state.
  bool step() { return stepper.step(state, params.dt, invMass, gravity); }
  template <class Hooks>
  bool step(Hooks& hooks) {
    return stepper.step(state, params.dt, invMass, gravity, hooks);
  }
  bool frame() {
    for (int s = 0; s < params.stepsPerFrame; ++s) {
      if (!step()) return false;
    }
    return true;
  }
  bool frames(int n) {
    for (int f = 0; f < n; ++f) {
      if (!frame()) return false;
    }
    return true;
  }
  /// Kinetic + stretch + torsion + gravitational energy (J).
  double energy() const {
    double e = 0.0;
    const auto& m = model.masses();
    for (int i = 0; i < size(); ++i) {
      e += 0.5 * m[i] * state.v[i].head<3>().cast<double>().squaredNorm();
      e -= m[i] * gravity.head<3>().cast<double>().dot(state.x[i].head<3>().cast<double>());
    }
    const StretchSprings& s = model.stretchSprings();
    for (int k = 0; k < s.size(); ++k) {
      const double len = (x(s.v1[k]) - x(s.v0[k])).cast<double>().norm();
      e += stretchEnergy(len, s.restLength[k], params.stretchK);
    }
    const TorsionSprings& h = model.torsionSprings();
    for (int k = 0; k < h.size(); ++k) {
      e += torsionEnergy(dihedralAngle(x(h.v0[k]), x(h.v1[k]), x(h.v2[k]), x(h.v3[k])),
                         h.restAngle[k], params.torsionW);
    }
    return e;
  }
};

// --- Setup ------------------------------------------------------------------------------

TEST(ClothXpbd, ColouringsPartitionTheConstraintsWithoutSharedVertices) {
  // Every hinge exactly once, every stretch spring exactly once (coloured on its own, or
  // carried by the hinge on its edge), and no two constraints of a colour share a vertex:
  // what makes the parallel sweep equal to a serial one.
  for (const TriMesh& mesh : {makeClothGrid(20, 15, 0.02f), makeClothLattice(17, 12, 0.02f),
                              makeClothTube(0.1f, 0.2f, 0.02f)}) {
    for (bool withHinges : {true, false}) {
      ClothParams p = xpbdParams();
      if (!withHinges) p.torsionW = 0.0f;
      const ClothModel model = ClothModel::fromMesh(mesh, p.arealDensity());
      const XpbdClothStepper xpbd(model, p);
      const StretchSprings& s = model.stretchSprings();
      const TorsionSprings& h = model.torsionSprings();
      EXPECT_EQ(xpbd.hingesCarryEdgeSprings(), withHinges);
      std::vector<int> springSeen(s.size(), 0);
      for (int e : xpbd.springColouring().order) ++springSeen[e];
      if (withHinges) {
        ASSERT_EQ(xpbd.hingeColouring().size(), h.size());
        for (int k = 0; k < h.size(); ++k) {
          if (h.edgeSpring[k] >= 0) ++springSeen[h.edgeSpring[k]];
        }
        // Springs on their own: only the boundary (few colours, few springs).
        EXPECT_LT(xpbd.springColouring().size(), s.size() / 5);
      } else {
        EXPECT_EQ(xpbd.hingeColouring().size(), 0);
      }
      for (int e = 0; e < s.size(); ++e) EXPECT_EQ(springSeen[e], 1) << "spring " << e;
      struct Check {
        const XpbdColouring& colouring;
        std::vector<const std::vector<int>*> vertices;
      };
      for (const Check& c : {Check{xpbd.springColouring(), {&s.v0, &s.v1}},
                             Check{xpbd.hingeColouring(), {&h.v0, &h.v1, &h.v2, &h.v3}}}) {
        ASSERT_EQ(c.colouring.colourBegin.back(), c.colouring.size());
        std::set<int> seen(c.colouring.order.begin(), c.colouring.order.end());
        EXPECT_EQ(static_cast<int>(seen.size()), c.colouring.size());
        for (int k = 0; k < c.colouring.colourCount(); ++k) {
          std::set<int> used;
          int prev = -1;
          for (int q = c.colouring.colourBegin[k]; q < c.colouring.colourBegin[k + 1]; ++q) {
            const int e = c.colouring.order[q];
            EXPECT_GT(e, prev);  // index order within a colour
            prev = e;
            for (const auto* list : c.vertices) {
              EXPECT_TRUE(used.insert((*list)[e]).second)
                  << "colour " << k << " shares vertex " << (*list)[e];
            }
          }
        }
        // Greedy on a valence-6 mesh: few colours (an edge touches ~10 others, a hinge ~30).
        EXPECT_LE(c.colouring.colourCount(), c.vertices.size() == 2 ? 12 : 40);
      }
    }
  }
}

TEST(ClothXpbd, OneSubstepProjectsTheClothForcesConstraints) {
  // One substep from rest positions perturbed, v = 0, no gravity or damping: x~ = x, then
  // per sweep the spring (0, 2) (on no hinge's edge), the hinge's edge spring (0, 1) and
  // the hinge, each projected with the formulas of ClothForces.h (stretch C = l - L,
  // alpha = 2/k; hinge C = wrap(angle - angle0) with dihedralAngle and
  // dihedralAngleGradient, alpha = 1/w). Vertex 1 is pinned.
  const std::vector<Vec3f> rest = {Vec3f(0, 0, 0), Vec3f(0.02f, 0, 0), Vec3f(0.009f, 0.017f, 0),
                                   Vec3f(0.011f, -0.015f, -0.008f)};
  const std::vector<float> masses = {0.001f, 0.0012f, 0.0008f, 0.0011f};
  const std::vector<Vec3f> start = {Vec3f(0.001f, 0.0005f, -0.0003f), Vec3f(0.02f, 0, 0),
                                    Vec3f(0.008f, 0.018f, 0.004f), Vec3f(0.012f, -0.016f, 0.002f)};
  for (int iterations : {1, 3}) {
    ClothParams p = xpbdParams("hard");
    p.gravity = 0.0f;
    p.damping = 0.0f;
    p.xpbdIterations = iterations;
    XpbdSim sim(ClothModel::fromElements(rest, masses, {{0, 1}, {0, 2}}, {{0, 1, 2, 3}}), p);
    sim.pin(1);
    for (int i = 0; i < 4; ++i) sim.state.x[i] = toVec4(start[i]);
    ASSERT_TRUE(sim.step());

    // Reference: the same Gauss-Seidel sweeps with the ClothForces.h functions, in double
    // where they allow.
    const double h = p.dt, aS = 2.0 / p.stretchK / (h * h), aH = 1.0 / p.torsionW / (h * h);
    std::vector<Vec3f> x = start;
    std::vector<double> w(4);
    for (int i = 0; i < 4; ++i) w[i] = i == 1 ? 0.0 : 1.0 / masses[i];
    double lamS[2] = {0, 0}, lamH = 0;
    const int springs[2][2] = {{0, 2}, {0, 1}};
    for (int it = 0; it < iterations; ++it) {
      for (int k = 0; k < 2; ++k) {
        const int a = springs[k][0], b = springs[k][1];
        const Vec3d d = (x[b] - x[a]).cast<double>();
        const double c = d.norm() - (rest[b] - rest[a]).norm();
        const double dl = (-c - aS * lamS[k]) / (w[a] + w[b] + aS);
        lamS[k] += dl;
        x[a] -= (w[a] * dl * d / d.norm()).cast<float>();
        x[b] += (w[b] * dl * d / d.norm()).cast<float>();
      }
      Vec3f g[4];
      dihedralAngleGradient(x[0], x[1], x[2], x[3], g);
      const float restAngle = dihedralAngle(rest[0], rest[1], rest[2], rest[3]);
      const double c = wrapAngle(dihedralAngle(x[0], x[1], x[2], x[3]) - restAngle);
      double denom = aH;
      for (int k = 0; k < 4; ++k) denom += w[k] * g[k].cast<double>().squaredNorm();
      const double dl = (-c - aH * lamH) / denom;
      lamH += dl;
      for (int k = 0; k < 4; ++k) x[k] += (w[k] * dl * g[k].cast<double>()).cast<float>();
    }
    for (int i = 0; i < 4; ++i) {
      const Vec3f moved = x[i] - start[i];
      EXPECT_LT((sim.x(i) - x[i]).norm(), 1e-4f * moved.norm() + 2e-9f)
          << "vertex " << i << " iterations " << iterations << ": xpbd " << sim.x(i).transpose()
          << " reference " << x[i].transpose();
      // v = (x - x_start) / h
      EXPECT_LT((sim.v(i) - moved / p.dt).norm(), 1e-4f * moved.norm() / p.dt + 1e-5f);
    }
    EXPECT_EQ(sim.x(1), start[1]);                   // pinned
    EXPECT_GT((sim.x(3) - start[3]).norm(), 1e-6f);  // the hinge moved its wing
  }
}

// --- Dynamics against analytic predictions ----------------------------------------------

TEST(ClothXpbd, FreeFallFollowsTheKinematics) {
  // Unconstrained vertices: predict v += h a, x += h v (symplectic Euler), so after n
  // substeps of h (t = n h): v = v0 + a t and x = x0 + v0 t + a t^2/2 + a h t/2, with
  // a = g + F_m / m. A pinned vertex moves with its kinematic velocity and keeps it. The
  // tolerances are float rounding: 900 additions to values of order 1 m and 5 m/s
  // (ulp/2 = 6e-8 m and 2.4e-7 m/s each).
  ClothParams p = frameStepParams("middle", 30);  // h = 1/900 s
  p.damping = 0.0f;
  const float m = 0.002f;
  XpbdSim sim(ClothModel::fromElements({Vec3f(0, 0, 1), Vec3f(0.5f, 0, 1), Vec3f(1, 0, 1)},
                                       {m, m, m}, {}, {}),
              p);
  const Vec3f v0(0.3f, -0.2f, 1.5f), fm(0.004f, 0.0f, 0.01f), vk(0.1f, 0.05f, 0.0f);
  sim.state.v[0] = toVec4(v0);
  sim.state.fExt[1] = toVec4(fm);
  sim.pin(2);
  sim.state.v[2] = toVec4(vk);
  const int frames = 30;
  ASSERT_TRUE(sim.frames(frames));
  const double t = frames * double(p.dt), h = double(p.dt) / p.xpbdSubsteps;
  const Vec3d g(0, 0, -p.gravity);
  const Vec3d a[2] = {g, g + fm.cast<double>() / m};
  const Vec3d vStart[2] = {v0.cast<double>(), Vec3d::Zero()};
  for (int i = 0; i < 2; ++i) {
    const Vec3d x0 = sim.model.restPositions()[i].cast<double>();
    const Vec3d discrete = x0 + vStart[i] * t + a[i] * (0.5 * t * t + 0.5 * h * t);
    const Vec3d continuous = x0 + vStart[i] * t + a[i] * (0.5 * t * t);
    EXPECT_LT((sim.x(i).cast<double>() - discrete).norm(), 1e-4) << "vertex " << i;
    EXPECT_LT((sim.x(i).cast<double>() - continuous).norm(), 0.5 * h * t * a[i].norm() + 1e-4);
    EXPECT_GT((sim.x(i).cast<double>() - continuous).norm(), 0.25 * h * t * a[i].norm());
    EXPECT_LT((sim.v(i).cast<double>() - (vStart[i] + a[i] * t)).norm(), 2e-4) << "vertex " << i;
  }
  EXPECT_LT((sim.x(2).cast<double>() - (Vec3d(1, 0, 1) + vk.cast<double>() * t)).norm(), 1e-4);
  EXPECT_EQ(sim.v(2), vk);  // never changed
}

TEST(ClothXpbd, SingleSpringPeriodIsBackwardEulersAndCloseToTheAnalyticOne) {
  // Two masses m on one spring (rest L, stretched by delta, released), no gravity or
  // damping. Continuous: l'' = -(k/m)(l - L), T = 2 pi sqrt(m/k) = 7.025 ms for k = 800,
  // m = 1 g (ClothSolver's test). One XPBD substep projects the single linear constraint
  // exactly: y = l - L obeys y_{n+1} = (y_n + h u_n) / (1 + (omega h)^2), u = (y_{n+1} -
  // y_n)/h, i.e. backward Euler: per substep a rotation by atan(omega h) and a contraction
  // by 1/sqrt(1 + (omega h)^2). So the period is T_h = 2 pi h / atan(omega h), longer
  // than T by ~(omega h)^2/3, and the amplitude decays by (1 + (omega h)^2)^(-T_h/(2h)) per
  // period: XPBD's numerical dissipation (9 % per period at h = 33 us, 60 % at 330 us).
  const float k = 800.0f, m = 0.001f, L = 0.02f, delta = 0.001f;
  const double omega = std::sqrt(double(k) / m), T = 2 * kPi / omega;
  for (int substeps : {1, 10}) {
    ClothParams p = xpbdParams();
    p.stretchK = k;
    p.gravity = 0.0f;
    p.damping = 0.0f;
    p.xpbdSubsteps = substeps;
    XpbdSim sim(ClothModel::fromElements({Vec3f(0, 0, 0), Vec3f(L, 0, 0)}, {m, m}, {{0, 1}}, {}),
                p);
    sim.state.x[1] = toVec4(Vec3f(L + delta, 0, 0));
    const double h = double(p.dt) / substeps, wh = omega * h;
    const double Th = 2 * kPi * h / std::atan(wh);
    const double decayPerPeriod = std::pow(1.0 + wh * wh, -0.5 * Th / h);
    // Step substep by substep (dt = h) to sample every one.
    ClothParams q = p;
    q.xpbdSubsteps = 1;
    XpbdClothStepper one(sim.model, q);
    std::vector<double> crossings, peaks;  // upward zero crossings (s), maxima of y
    double prev = delta, peak = 0.0;
    const int periods = substeps == 1 ? 4 : 15;
    for (int n = 1; n <= static_cast<int>(periods * Th / h); ++n) {
      ASSERT_TRUE(one.step(sim.state, static_cast<float>(h), sim.invMass, sim.gravity));
      const double y = double(sim.x(1).x()) - double(sim.x(0).x()) - L;
      if (prev < 0.0 && y >= 0.0) {
        crossings.push_back((n - 1 + prev / (prev - y)) * h);
        if (crossings.size() > 1) peaks.push_back(peak);
        peak = 0.0;
      }
      if (!crossings.empty()) peak = std::max(peak, y);
      prev = y;
    }
    ASSERT_GE(crossings.size(), 3u) << "substeps " << substeps;
    const double measured = (crossings.back() - crossings.front()) / (crossings.size() - 1);
    EXPECT_NEAR(measured, Th, 2e-3 * Th) << "substeps " << substeps;
    const double ratio = peaks.back() / peaks.front();
    const double predicted = std::pow(decayPerPeriod, double(peaks.size() - 1));
    EXPECT_NEAR(ratio, predicted, 0.02 * predicted + 0.02) << "substeps " << substeps;
    if (substeps == 10) {
      // 33 us substeps (the paper's dt in 10): within 0.1 % of 2 pi sqrt(m/k).
      EXPECT_NEAR(measured, T, 1e-3 * T);
    }
    // Momentum: the centre of mass stays at L/2 + delta/2.
    EXPECT_NEAR(0.5 * (sim.x(0).x() + sim.x(1).x()), 0.5 * (L + delta), 1e-7);
  }
}

TEST(ClothXpbd, HangingSheetSettlesToThePredictedStretch) {
  // ClothSolver's test (test_cloth_solver.cpp) with its analytic strain: a 10 x 30 sheet of
  // 2 cm squares hangs from its pinned top row; e_v = 2 W_j / (k h (nu + 1 + nu/3)) away
  // from the clamped top, and the bottom row's drop lies between the free and the clamped
  // (nu + 1 + nu/2) readings. XPBD's compliance 2/k gives the spring force (k/2)(l - L) and
  // its implicit damping leaves the statics alone, so converged XPBD has the same rest
  // shape as ClothSolver: checked against both, at the paper's dt (100 substeps per frame)
  // with 2 sweeps per substep and at 40 substeps per frame with 4.
  //
  // One sweep per substep does not converge the constraint forces: at rest every
  // vertex's prediction moves by h^2 g, so an interior constraint of the first colour
  // sees its rest-state length and relaxes by the factor alpha~ / (W + alpha~) =
  // 1 / (1 + (omega h)^2) (omega^2 = k / m), and must stretch (omega h)^2 more to carry its
  // load; the later colours compensate. With the paper's dt that is +8 % on every other
  // band (checked below): use 2 sweeps, or ~4x more substeps, where statics matter.
  const int nu = 10, nv = 30;
  const float h = 0.02f;
  const TriMesh mesh = makeClothGrid(nu, nv, h, Vec3f::Zero(), Vec3f::UnitX(), -Vec3f::UnitZ());
  auto row = [&](int j, int i) { return j * (nu + 1) + i; };
  const std::vector<int> bands = {nv / 3, nv / 2, 2 * nv / 3};
  const auto strain = [&](auto position, int j) {
    return ((position(row(j + 1, nu / 2)) - position(row(j, nu / 2))).norm() - h) / h;
  };

  ClothParams pe = xpbdParams("middle");
  pe.integrator = ClothIntegrator::kSymplecticEuler;
  ClothSolver euler(ClothModel::fromMesh(mesh, pe.arealDensity()), pe);
  for (int i = 0; i <= nu; ++i) euler.pin(i);
  for (int f = 0; f < 60; ++f) euler.advanceFrame();  // 2 s

  struct Case {
    int substepsPerFrame, iterations;
  };
  std::vector<double> converged;
  for (const Case& c : {Case{100, 2}, Case{40, 4}, Case{100, 1}}) {
    ClothParams p = frameStepParams("middle", c.substepsPerFrame);
    p.dt = pe.dt * pe.stepsPerFrame;
    p.xpbdIterations = c.iterations;
    const std::string what = std::to_string(c.substepsPerFrame) + " substeps/frame x " +
                             std::to_string(c.iterations) + " sweeps";
    XpbdSim s(ClothModel::fromMesh(mesh, p.arealDensity()), p);
    for (int i = 0; i <= nu; ++i) s.pin(i);
    ASSERT_TRUE(s.frames(60)) << what;  // 2 s
    float vmax = 0.0f;
    double dmax = 0.0;
    for (int i = 0; i < s.size(); ++i) {
      vmax = std::max(vmax, s.v(i).norm());
      dmax = std::max(dmax, double((s.x(i) - euler.position(i)).norm()));
    }
    EXPECT_LT(vmax, 1e-3f) << what;
    const auto xpbdPos = [&](int i) { return s.x(i); };
    if (c.iterations == 1) {
      // The one-sweep bias: (omega h)^2 = h^2 (k/2)(1/m_0 + 1/m_1) on the first-coloured
      // bands (the checkerboard grid's masses alternate, 1.54 g and 0.77 g), none below -1 %.
      const double h1 = double(p.dt) / p.xpbdSubsteps;
      const auto& m = s.model.masses();
      const double wh2 = h1 * h1 * 0.5 * p.stretchK *
                         (1.0 / m[row(nv / 2, nu / 2)] + 1.0 / m[row(nv / 2 + 1, nu / 2)]);
      double worst = 0.0;
      for (std::size_t b = 0; b < bands.size(); ++b) {
        const double ratio = strain(xpbdPos, bands[b]) / converged[b] - 1.0;
        EXPECT_GT(ratio, -0.01) << "band " << bands[b];
        worst = std::max(worst, ratio);
      }
      std::printf(
          "[ xpbd     ] hanging sheet, %s: band strain up to %+.1f %% off the converged "
          "one ((omega h)^2 = %.1f %%), max |x - x_euler| %.1e m\n",
          what.c_str(), 100 * worst, 100 * wh2, dmax);
      EXPECT_GT(worst, 0.5 * wh2);
      EXPECT_LT(worst, 1.5 * wh2);
      continue;
    }
    // Same rest shape as the force model, to a few micrometres.
    EXPECT_LT(dmax, 5e-5) << what;
    const auto& mass = s.model.masses();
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
    for (int j : bands) {
      EXPECT_NEAR(strain(xpbdPos, j), free[j], 0.03 * free[j]) << "band " << j << ", " << what;
      if (converged.size() < bands.size()) converged.push_back(strain(xpbdPos, j));
    }
    double drop = 0.0;
    for (int i = 0; i <= nu; ++i) {
      drop += (mesh.vertices[row(nv, i)].z() - s.x(row(nv, i)).z()) / (nu + 1);
    }
    EXPECT_GT(drop, dropClamped) << what;
    EXPECT_LT(drop, dropFree) << what;
    for (int i = 0; i < s.size(); ++i) EXPECT_NEAR(s.x(i).y(), 0.0f, 1e-6f) << what;
  }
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

TEST(ClothXpbd, FoldedStripReturnsToItsSignedRestAngle) {
  const float deg = static_cast<float>(kPi / 180.0);
  struct Case {
    float rest, start;
  };
  for (const ClothParams& base : {xpbdParams("middle"), frameStepParams("middle", 20)}) {
    for (const Case& c : {Case{0.0f, 30 * deg}, Case{0.0f, -30 * deg}, Case{60 * deg, 0.0f},
                          Case{60 * deg, -30 * deg}, Case{60 * deg, 100 * deg},
                          Case{-60 * deg, 30 * deg}, Case{-60 * deg, -120 * deg}}) {
      ClothParams p = base;
      p.gravity = 0.0f;
      XpbdSim s(ClothModel::fromMesh(foldedStrip(c.rest), p.arealDensity()), p);
      s.state.x[3] = toVec4(wing3(c.start));
      const auto angle = [&] { return dihedralAngle(s.x(0), s.x(1), s.x(2), s.x(3)); };
      ASSERT_NEAR(angle(), c.start, 1e-5f);
      ASSERT_TRUE(s.frames(30));  // 1 s
      EXPECT_NEAR(angle(), c.rest, 1e-3f)
          << "rest " << c.rest / deg << " start " << c.start / deg << ", "
          << p.stepsPerFrame * p.xpbdSubsteps << " substeps/frame";
    }
  }
}

TEST(ClothXpbd, EachDampingReadingDecaysAtItsPredictedRate) {
  // Each reading is a rate lambda on the free vertices, treated implicitly (XPBD is
  // backward Euler): v <- (v + h a) / (1 + h lambda) per substep. force: lambda = c / m_ref
  // (F = -c m_i/m_ref v, 100/s, any vertex mass); linear: lambda = c; per_step: lambda =
  // -ln(1 - c) / dt. (1 + h lambda)^-n approaches exp(-lambda t) as h shrinks.
  for (int substeps : {1, 4}) {
    for (DampingMode mode : {DampingMode::kForce, DampingMode::kLinear, DampingMode::kPerStep}) {
      for (float massScale : {1.0f, 3.0f}) {
        ClothParams p = xpbdParams();
        p.gravity = 0.0f;
        p.dampingMode = mode;
        p.xpbdSubsteps = substeps;
        XpbdSim s(ClothModel::fromElements({Vec3f(0, 0, 0)}, {massScale * p.vertexMassKg}, {}, {}),
                  p);
        s.state.v[0] = toVec4(Vec3f(1.0f, -0.5f, 0.0f));
        const int steps = 200;
        for (int n = 0; n < steps; ++n) ASSERT_TRUE(s.step());
        double lambda = 0.0;
        switch (mode) {
          case DampingMode::kForce:
            lambda = p.damping / p.vertexMassKg;
            break;
          case DampingMode::kLinear:
            lambda = p.damping;
            break;
          case DampingMode::kPerStep:
            lambda = -std::log(1.0 - double(p.damping)) / p.dt;
            break;
        }
        EXPECT_NEAR(s.stepper.dampingRate(p.dt), lambda, 1e-6 * lambda);
        const double h = double(p.dt) / substeps, t = steps * double(p.dt);
        const double expected = std::pow(1.0 + h * lambda, -double(steps * substeps));
        const std::string what = std::string(dampingModeName(mode)) + " substeps " +
                                 std::to_string(substeps) + " mass x" + std::to_string(massScale);
        EXPECT_NEAR(s.v(0).x(), expected, 2e-4 * expected) << what;
        EXPECT_NEAR(s.v(0).y(), -0.5 * expected, 2e-4 * expected) << what;
        // Decay rate within h lambda / 2 of lambda (and float rounding of the factor
        // 1 / (1 + h lambda), which is 1 - 8e-6 for "linear").
        const double rate = -std::log(double(s.v(0).x())) / t;
        EXPECT_NEAR(rate, lambda, 0.5 * h * lambda * lambda + 0.01 * lambda) << what;
      }
    }
  }
  // Implicit: at any substep, a falling vertex reaches the terminal velocity g / lambda of
  // m v' = m g - c (m / m_ref) v (0.098 m/s), including a single 1/30 s substep where an
  // explicit damping factor 1 - h c / m_ref = -2.3 would diverge.
  for (int substeps : {1, 100}) {
    ClothParams p = frameStepParams("middle", substeps);
    XpbdSim s(ClothModel::fromElements({Vec3f(0, 0, 0)}, {p.vertexMassKg}, {}, {}), p);
    ASSERT_TRUE(s.frames(30));
    EXPECT_NEAR(s.v(0).z(), -p.gravity * p.vertexMassKg / p.damping, 1e-6) << substeps;
  }
}

TEST(ClothXpbd, AgreesWithSymplecticEulerOnASwingingSheet) {
  // Two independent schemes on the same model: a 21 x 21 sheet released horizontally from
  // its pinned first row swings down for 0.3 s with the light "linear" damping (it falls
  // ~20 cm). Reference: ClothSolver at dt/8. XPBD converges to it at first order in h
  // (measured rms 1.0 mm at 100 substeps per frame, 0.14 mm at 400; ClothSolver itself at
  // the paper's dt: 0.27 mm).
  const int n = 20, frames = 9;
  ClothParams pe = xpbdParams("middle");
  pe.integrator = ClothIntegrator::kSymplecticEuler;
  pe.dampingMode = DampingMode::kLinear;
  const ClothModel model = ClothModel::fromMesh(makeClothGrid(n, n, 0.02f), pe.arealDensity());
  ClothParams pr = pe;
  pr.dt = pe.dt / 8;
  pr.stepsPerFrame = 8 * pe.stepsPerFrame;
  ClothSolver ref(model, pr), euler(model, pe);
  for (int i = 0; i <= n; ++i) ref.pin(i), euler.pin(i);
  for (int f = 0; f < frames; ++f) ref.advanceFrame(), euler.advanceFrame();
  const auto rmsFromRef = [&](auto position) {
    double sum = 0.0;
    for (int i = 0; i < model.vertexCount(); ++i) {
      sum += double((position(i) - ref.position(i)).squaredNorm());
    }
    return std::sqrt(sum / model.vertexCount());
  };
  double drop = 0.0;
  for (int i = 0; i < model.vertexCount(); ++i) drop -= ref.position(i).z() / model.vertexCount();
  EXPECT_GT(drop, 0.15);
  const double eEuler = rmsFromRef([&](int i) { return euler.position(i); });
  double err[2];
  const int substeps[2] = {100, 400};
  for (int k = 0; k < 2; ++k) {
    ClothParams p = frameStepParams("middle", substeps[k]);
    p.dt = pe.dt * pe.stepsPerFrame;  // the same 33 ms frame
    p.dampingMode = DampingMode::kLinear;
    XpbdSim s(model, p);
    for (int i = 0; i <= n; ++i) s.pin(i);
    ASSERT_TRUE(s.frames(frames));
    err[k] = rmsFromRef([&](int i) { return s.x(i); });
  }
  std::printf(
      "[ xpbd     ] swinging sheet, 0.3 s (mean drop %.3f m): rms distance to ClothSolver "
      "at dt/8: xpbd %.2e m (100 substeps/frame), %.2e m (400); ClothSolver at dt %.2e m\n",
      drop, err[0], err[1], eEuler);
  EXPECT_LT(err[0], 2.5e-3);
  EXPECT_LT(err[1], 3e-4);
  EXPECT_LT(err[1], 0.35 * err[0]);  // first order: 0.25
}

// --- Stability --------------------------------------------------------------------------

TEST(ClothXpbd, HardMaterialStaysStableAtThePapersStepAndAtWholeFrameSteps) {
  // A 21 x 21 sheet released horizontally from its pinned first row swings down and folds.
  // (a) 10,000 steps of 0.33 ms (one substep each) for all materials and both damping
  // readings: no NaN and no energy gain (gravity is the only source; the pinned row does
  // no work). (b) The hard material at one 1/30 s step per frame with 40, 20 and even 2
  // substeps (17 ms; symplectic Euler diverges beyond ~0.9 ms for this material), and a
  // single 33 ms substep with 10 sweeps, for 2 s. There the sweeps do not converge and
  // the sheet is effectively softer than k, w (at 2 substeps it sags far: no accuracy,
  // only boundedness), so the elastic energy measured with the nominal k, w is no measure;
  // the kinetic energy must still come from gravity alone: E_kin + E_grav <= E_0.
  // (Not covered: one 33 ms substep with ONE sweep, which with the light "linear" damping
  // gains kinetic energy through the nonlinear hinges, +28 J in 2 s, though it stays
  // finite.)
  struct Case {
    ClothParams p;
    int frames;
  };
  std::vector<Case> cases;
  for (const char* material : {"hard", "middle", "soft"}) {
    for (DampingMode mode : {DampingMode::kForce, DampingMode::kLinear}) {
      ClothParams p = xpbdParams(material);
      p.dampingMode = mode;
      cases.push_back({p, 100});  // 100 frames x 100 steps = 10,000 steps of 0.33 ms
    }
  }
  for (int substeps : {40, 20, 2, 1}) {
    for (DampingMode mode : {DampingMode::kForce, DampingMode::kLinear}) {
      ClothParams p = frameStepParams("hard", substeps);
      p.dampingMode = mode;
      if (substeps == 1) p.xpbdIterations = 10;
      cases.push_back({p, 60});
    }
  }
  const int n = 20;
  for (const Case& c : cases) {
    const ClothParams& p = c.p;
    const bool small = p.xpbdSubsteps == 1 && p.dt < 0.001f;
    const std::string what = p.material + " " + dampingModeName(p.dampingMode) + ", dt " +
                             std::to_string(p.dt) + " x " + std::to_string(p.xpbdSubsteps) + " x " +
                             std::to_string(p.xpbdIterations);
    XpbdSim s(ClothModel::fromMesh(makeClothGrid(n, n, 0.02f), p.arealDensity()), p);
    for (int i = 0; i <= n; ++i) s.pin(i);
    const double scale = s.model.totalMass() * p.gravity * 0.4;  // J
    const double e0 = s.energy();
    double emax = -1e300, motionMax = -1e300;
    for (int f = 0; f < c.frames; ++f) {
      ASSERT_TRUE(s.frame()) << what << " frame " << f;
      double kinetic = 0.0, grav = 0.0;
      for (int i = 0; i < s.size(); ++i) {
        kinetic += 0.5 * s.model.masses()[i] * s.v(i).cast<double>().squaredNorm();
        grav += s.model.masses()[i] * p.gravity * s.x(i).z();
      }
      motionMax = std::max(motionMax, kinetic + grav);
      emax = std::max(emax, s.energy());
    }
    EXPECT_LT(motionMax - e0, 1e-3 * scale) << what;
    if (small) {
      EXPECT_LT(emax - e0, 2e-3 * scale) << what;
    }
    double zMean = 0.0;
    for (int i = 0; i < s.size(); ++i) zMean += s.x(i).z() / s.size();
    EXPECT_LT(zMean, -0.05) << what;
    std::printf(
        "[ xpbd     ] %-32s max E - E0 %+.2e J, max E_kin + E_grav - E0 %+.2e J "
        "(scale %.2f J), mean z %.3f m\n",
        what.c_str(), emax - e0, motionMax - e0, scale, zMean);
  }
}

// --- Pins, hooks, threads, NaN ----------------------------------------------------------

TEST(ClothXpbd, PinsAndKinematicTargets) {
  // ClothSolver's protocol: pinned vertices have inverse mass 0 and keep their velocity (0,
  // or the kinematic velocity (target - x) / T of pinTo), moving by x += h v.
  const ClothParams p = xpbdParams();
  XpbdSim s(ClothModel::fromMesh(makeClothGrid(4, 4, 0.02f), p.arealDensity()), p);
  s.pin(0);
  s.pin(4);
  const Vec3f start = s.x(4), target = start + Vec3f(0.01f, 0.0f, 0.02f);
  const float T = p.dt * p.stepsPerFrame;
  s.state.v[4] = toVec4((target - start) / T);
  const Vec3f vk = s.v(4);
  ASSERT_TRUE(s.frame());
  EXPECT_LT((s.x(4) - target).norm(), 1e-6f);
  EXPECT_EQ(s.v(4), vk);
  EXPECT_EQ(s.x(0), s.model.restPositions()[0]);
  EXPECT_NE(s.x(24), s.model.restPositions()[24]);  // free vertices moved
  // Released: it falls.
  s.invMass = XpbdClothStepper::inverseMasses(s.model, std::vector<char>(s.size(), 0));
  const float z0 = s.x(0).z();
  ASSERT_TRUE(s.frames(3));
  EXPECT_LT(s.x(0).z(), z0);
  EXPECT_THROW(XpbdClothStepper::inverseMasses(s.model, std::vector<char>(3, 0)),
               std::invalid_argument);
}

/// Keeps every vertex above the floor z = 0 by projecting positions only; records the
/// calls.
struct FloorHooks : XpbdNoHooks {
  const XpbdClothStepper* stepper = nullptr;
  int projections = 0, afters = 0;
  bool protocolOk = true;
  float minZ = 1e9f;
  void projectPositions(const XpbdSubstep& s, ClothState& state) {
    ++projections;
    protocolOk = protocolOk && s.start == stepper->previousPositions().data() && s.count == 8 &&
                 s.index == (projections - 1) % 8 && s.h > 0.0f;
    for (Vec4f& x : state.x) x[2] = std::max(x[2], 0.0f);
  }
  void afterSubstep(const XpbdSubstep& s, ClothState& state) {
    ++afters;
    protocolOk = protocolOk && s.stepFraction() == float(s.index + 1) / 8.0f;
    for (const Vec4f& x : state.x) minZ = std::min(minZ, x[2]);
  }
};

TEST(ClothXpbd, PositionProjectingHookStopsTheMotion) {
  // A sheet falls 5 cm onto the floor z = 0 (in 0.6 s at the default damping's terminal
  // speed). The hook only moves positions; XPBD's velocity
  // (x - x_start) / h then loses the inward part by itself, so the sheet comes to rest on
  // the floor (no penetration, no bounce). Without the hook it falls through.
  ClothParams p = frameStepParams("middle", 8);
  XpbdSim s(
      ClothModel::fromMesh(makeClothGrid(10, 10, 0.02f, Vec3f(0, 0, 0.05f)), p.arealDensity()), p);
  FloorHooks hooks;
  hooks.stepper = &s.stepper;
  for (int f = 0; f < 30; ++f) ASSERT_TRUE(s.step(hooks));
  EXPECT_TRUE(hooks.protocolOk);
  EXPECT_EQ(hooks.projections, 30 * 8);
  EXPECT_EQ(hooks.afters, 30 * 8);
  EXPECT_GE(hooks.minZ, 0.0f);
  for (int i = 0; i < s.size(); ++i) {
    EXPECT_NEAR(s.x(i).z(), 0.0f, 1e-4f) << i;
    EXPECT_LT(s.v(i).norm(), 0.01f) << i;
  }
  XpbdSim fall(
      ClothModel::fromMesh(makeClothGrid(10, 10, 0.02f, Vec3f(0, 0, 0.05f)), p.arealDensity()), p);
  ASSERT_TRUE(fall.frames(30));
  EXPECT_LT(fall.x(60).z(), -0.03f);  // terminal speed 0.098 m/s with the default damping
}

TEST(ClothXpbd, OneAndTwoThreadsGiveIdenticalResults) {
  // 5041 vertices: every colour and the vertex passes split into two parts on two threads.
  auto run = [](int threads, int iterations) {
    tbb::task_arena arena(threads);
    ClothState out;
    arena.execute([&] {
      const int n = 70;
      ClothParams p = frameStepParams("hard", 10);
      p.xpbdIterations = iterations;
      XpbdSim s(ClothModel::fromMesh(makeClothGrid(n, n, 0.02f), p.arealDensity()), p);
      for (int i = 0; i <= n; ++i) s.pin(i);
      s.state.v[n / 2] = Vec4f(0.3f, 0.1f, 0.5f, 0.0f);  // kinematic
      for (int i = 0; i < s.size(); i += 7) s.state.fExt[i] = Vec4f(0.001f, 0, 0.002f, 0);
      for (int f = 0; f < 3; ++f) EXPECT_TRUE(s.frame());
      out = s.state;
    });
    return out;
  };
  for (int iterations : {1, 2}) {
    const ClothState a = run(1, iterations), b = run(2, iterations);
    // A checksum of the bits, to compare builds (e.g. kernel clones for other CPUs).
    std::uint64_t hash = 1469598103934665603ull;  // FNV-1a
    for (const std::vector<Vec4f>* q : {&a.x, &a.v}) {
      const auto* bytes = reinterpret_cast<const unsigned char*>(q->data());
      for (std::size_t k = 0; k < q->size() * sizeof(Vec4f); ++k) {
        hash = (hash ^ bytes[k]) * 1099511628211ull;
      }
    }
    std::printf("[ xpbd     ] %d sweep(s): state checksum %016llx\n", iterations,
                static_cast<unsigned long long>(hash));
    ASSERT_EQ(a.x.size(), b.x.size());
    EXPECT_EQ(std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(Vec4f)), 0) << iterations;
    EXPECT_EQ(std::memcmp(a.v.data(), b.v.data(), a.v.size() * sizeof(Vec4f)), 0) << iterations;
  }
}

/// Writes a NaN into vertex 5 after the constraint sweeps of substep 2.
struct PoisonHooks : XpbdNoHooks {
  void projectPositions(const XpbdSubstep& s, ClothState& state) {
    if (s.index == 2) state.x[5][1] = std::numeric_limits<float>::quiet_NaN();
  }
};

TEST(ClothXpbd, NonFiniteStateIsDetected) {
  const ClothParams p = frameStepParams("middle", 5);
  const ClothModel model = ClothModel::fromMesh(makeClothGrid(6, 6, 0.02f), p.arealDensity());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  {
    XpbdSim s(model, p);
    ASSERT_TRUE(s.frames(2));
    EXPECT_EQ(s.stepper.failedSubstep(), -1);
    s.state.x[23][0] = nan;
    EXPECT_FALSE(s.step());
    EXPECT_EQ(s.stepper.failedSubstep(), 0);
    EXPECT_TRUE(s.stepper.failedOnInput());
    EXPECT_TRUE(std::isnan(s.stepper.previousPositions()[23][0]));  // the input, for naming it
  }
  {
    XpbdSim s(model, p);
    s.state.fExt[17] = Vec4f(0, nan, 0, 0);
    EXPECT_FALSE(s.step());
    EXPECT_TRUE(s.stepper.failedOnInput());
  }
  {
    // F_m on a pinned vertex moves nothing but is still bad input.
    XpbdSim s(model, p);
    s.pin(3);
    s.state.fExt[3] = Vec4f(inf, 0, 0, 0);
    EXPECT_FALSE(s.step());
    EXPECT_TRUE(s.stepper.failedOnInput());
  }
  {
    XpbdSim s(model, p);
    s.state.v[9] = Vec4f(0, 0, inf, 0);
    EXPECT_FALSE(s.step());
  }
  {
    XpbdSim s(model, p);
    PoisonHooks poison;
    EXPECT_FALSE(s.step(poison));
    EXPECT_EQ(s.stepper.failedSubstep(), 2);
    EXPECT_FALSE(s.stepper.failedOnInput());
  }
  {
    XpbdSim s(model, p);
    std::vector<float> shortMass(3, 1.0f);
    EXPECT_THROW((void)s.stepper.step(s.state, p.dt, shortMass, s.gravity), std::invalid_argument);
    EXPECT_THROW((void)s.stepper.step(s.state, 0.0f, s.invMass, s.gravity), std::invalid_argument);
    EXPECT_THROW(s.stepper.setSubsteps(0), std::invalid_argument);
  }
}

TEST(ClothXpbd, ConfigSelectsXpbdWithItsSubstepsAndIterations) {
  Config c = Config::loadDefaults(std::filesystem::path(SIMULCAP_SOURCE_DIR) / "configs" /
                                  "default.jsonc");
  const ClothParams d = ClothParams::fromConfig(c);
  EXPECT_EQ(d.xpbdSubsteps, 1);
  EXPECT_EQ(d.xpbdIterations, 1);
  c.set("cloth.integrator=xpbd");
  c.set("cloth.xpbd_substeps=30");
  c.set("cloth.xpbd_iterations=2");
  const ClothParams p = ClothParams::fromConfig(c);
  EXPECT_EQ(p.integrator, ClothIntegrator::kXpbd);
  EXPECT_EQ(p.xpbdSubsteps, 30);
  EXPECT_EQ(p.xpbdIterations, 2);
  const XpbdClothStepper xpbd(ClothModel::fromMesh(makeClothGrid(3, 3, 0.02f), p.arealDensity()),
                              p);
  EXPECT_EQ(xpbd.substeps(), 30);
  EXPECT_EQ(xpbd.iterations(), 2);
  Config bad = c;
  bad.set("cloth.xpbd_substeps=0");
  EXPECT_THROW(ClothParams::fromConfig(bad), UsageError);
  Config implicit = c;
  implicit.set("cloth.integrator=implicit_euler");
  EXPECT_THROW(ClothParams::fromConfig(implicit), UsageError);
}

}  // namespace
}  // namespace simulcap
