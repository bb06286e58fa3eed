#pragma once
/// @file ClothXpbd.h
/// @brief A second, independent integrator for the paper's cloth (Sec. 4.2.1), for
/// ground truth that is not produced by the scheme under evaluation: XPBD (Macklin, Mueller
/// and Chentanez 2016, "XPBD: position-based simulation of compliant constrained
/// dynamics") run with small substeps and one constraint sweep each (Macklin et al. 2019,
/// "Small steps in physics simulation"), with a configurable number of sweeps.
///
/// Constraints on the same ClothModel, with compliances that give the same potentials as
/// the force model (E = C^2 / (2 alpha)):
///
///   stretch, every StretchSpring:  C = l - L,                     alpha = 2 / k
///       (the paper's spring has E = (k/4)(l - L)^2: stiffness k/2 along the spring)
///   torsion, every TorsionSpring:  C = wrap(angle - angle0),     alpha = 1 / w
///       (E = w d_alpha^2 / 2; the signed angle and the Bridson et al. 2003 gradient of
///       ClothForces.h, finite at a flat hinge)
///
/// One substep of length h = dt / substeps, per vertex i with inverse mass w_i (0: pinned)
/// and the damping rate lambda of ClothParams' reading (below):
///
///   1. predict   v_i <- (v_i + h (g + w_i F_m,i)) / (1 + h lambda)   (free vertices only)
///                x~_i = x_i + h v_i                                   (all, pinned too)
///   2. solve     `iterations` Gauss-Seidel sweeps, each: the stretch constraints on no
///                hinge's edge (the boundary), then every hinge, each together with the
///                stretch constraint on its own edge (first the spring, then the angle;
///                same four vertices). Every constraint is projected with
///                  d_lambda = (-C - alpha~ lambda) / (sum_k w_k |grad_k C|^2 + alpha~),
///                  x_k += w_k grad_k C d_lambda,  lambda += d_lambda,
///                  alpha~ = alpha (1 + h lambda) / h^2
///                (lambda starts at 0 in every substep). Without hinges (or with w = 0)
///                all springs are projected on their own.
///   3. hook      hooks.projectPositions(sub, state): state.x holds the solved positions
///   4. velocity  v_i <- v_i + (x_i - x~_i) / h  (= (x_i - x_i,start) / h, XPBD's velocity)
///                for free vertices; pinned vertices keep theirs
///   5. hook      hooks.afterSubstep(sub, state): may edit x and v, as ClothHooks.h's
///                afterStep does (velocity-level collision response, friction)
///
/// The corrections x - x~ are accumulated separately from x~ during the sweeps, and step 4
/// uses them (plus any hook displacement): the rounding of positions far from the origin
/// (1e-7 m at 1 m) never enters the velocity amplified by 1/h, and an unconstrained vertex
/// keeps its velocity exactly (free fall is symplectic Euler).
///
/// Damping: each reading is a rate lambda on the free vertices: force (F = -c m_i/m_ref v)
/// lambda = c / m_ref; linear (v *= 1 - c dt per step) lambda = c; per_step (v *= 1 - c per
/// step) lambda = -ln(1 - c) / dt. It is treated implicitly like the springs (XPBD is
/// backward Euler): with the factor 1 / (1 + h lambda) on the prediction and the masses,
/// i.e. the compliances, scaled by 1 + h lambda, a substep is backward Euler for
/// m v' = F - lambda m v. So the damping never changes a rest shape (the constraints carry
/// exactly m g), a falling vertex reaches g / lambda at any h, and a step of 33 ms is as
/// stable as one of 0.33 ms (an explicit factor 1 - h c/m_ref turns negative beyond
/// h = 10 ms). Velocity decays by (1 + h lambda)^-1 per substep.
///
/// Pins and kinematic targets: a vertex with inverse mass 0 is moved by x += h v with its
/// own velocity, which the stepper never changes: 0 for a fixed pin, or the kinematic
/// velocity that ClothSolver::pinTo sets. So ClothSolver passes its pin flags as
/// inverseMasses(model, pinned) and its state as is.
///
/// Accuracy (tests/cloth/test_cloth_xpbd.cpp): XPBD converges to the force model at first
/// order in h. One sweep per substep leaves the constraint forces unconverged: at rest an
/// interior constraint projected before its neighbours relaxes by 1 / (1 + (omega h)^2)
/// (omega^2 = (k/2)(w_0 + w_1)) and must stretch (omega h)^2 more to carry its load, so
/// with the paper's dt (100 substeps per frame) every other band of a hanging sheet is
/// ~8 % too long (0.4 mm on 60 cm). Two sweeps remove that (0.1 %, 4 um from
/// ClothSolver's rest shape); for motion, smaller substeps help more than sweeps. At
/// 20-40 substeps per 1/30 s frame the unconverged sweeps make the cloth effectively
/// softer than k, w (stable, not accurate), and a single 33 ms substep with one sweep can
/// gain energy through the nonlinear hinges (stays finite).
///
/// Parallel, deterministic Gauss-Seidel: the hinges and the boundary springs are each
/// coloured once (greedy, in index order) so that no two constraints of a colour share a
/// vertex. Colours run one after another, the constraints of a colour in parallel (one
/// contiguous part per thread, in batches of 64 whose math loop vectorises). A constraint
/// reads and writes only its own vertices, so the result equals a serial sweep in the
/// colour order and is bit-identical for any thread count (module built with
/// -ffp-contract=off; the kernels are compiled for AVX-512, AVX2 and SSE2 like
/// ClothKernels, all rounding alike). Cost on the 5041-vertex benchmark sheet: ~0.27 ms
/// per substep on one core (26 ms per frame at 100 substeps); two threads gain little
/// there, as 20 fork-joins per substep cost about as much as they save on this machine.

#include <stdexcept>
#include <type_traits>
#include <vector>

#include "cloth/ClothModel.h"
#include "cloth/ClothParams.h"
#include "cloth/ClothState.h"

namespace simulcap {

/// @brief What a substep hook is told.
struct XpbdSubstep {
  int index = 0;                   ///< 0-based substep within the current step
  int count = 1;                   ///< substeps in the current step
  float h = 0.0f;                  ///< substep length, s
  const Vec4f* start = nullptr;    ///< positions at the start of this substep (CCD: the
                                   ///< segment start; state.x is its end)
  const float* invMass = nullptr;  ///< the step's inverse masses (0: pinned)
  /// @brief End of this substep as a fraction of the step: (index + 1) / count (the body
  /// interpolation factor within the step).
  float stepFraction() const { return static_cast<float>(index + 1) / static_cast<float>(count); }
};

/// @brief The empty substep hook set; derive from it and hide the calls you need:
///
///   void projectPositions(const XpbdSubstep& s, ClothState& state);
///       After the constraint sweeps, before the velocity update: move state.x (e.g. out
///       of a body). The velocity then follows from the projected positions
///       (v = (x - start) / h), so a pure position projection also stops the inward motion.
///   void afterSubstep(const XpbdSubstep& s, ClothState& state);
///       After the velocity update: x and v are final for this substep and may both be
///       edited (ClothHooks.h's afterStep protocol: project x, fix v).
struct XpbdNoHooks {
  void projectPositions(const XpbdSubstep&, ClothState&) {}
  void afterSubstep(const XpbdSubstep&, ClothState&) {}
};

/// @brief A partition of constraint indices into colours: order lists the indices colour
/// by colour (increasing within a colour), colour c is order[colourBegin[c] ..
/// colourBegin[c + 1]). No two constraints of one colour share a vertex.
struct XpbdColouring {
  std::vector<int> order;
  std::vector<int> colourBegin{0};
  int colourCount() const { return static_cast<int>(colourBegin.size()) - 1; }
  int size() const { return static_cast<int>(order.size()); }
};

/// @brief Greedy colouring of constraints in index order (each takes the first colour that
/// none of its vertices has yet; deterministic): constraint c has the vertices
/// (*vertexLists[s])[c] for every slot s (all lists equally long, indices < vertexCount).
XpbdColouring colourConstraints(int vertexCount,
                                const std::vector<const std::vector<int>*>& vertexLists);

class XpbdClothStepper {
 public:
  /// @brief One-time setup: colours the model's stretch springs and hinges and lays them
  /// out colour by colour in flat arrays. Uses params' k, w, damping reading, m_ref,
  /// xpbdSubsteps and xpbdIterations (not its dt: step() is given dt). Throws
  /// UsageError for invalid params (ClothParams::validate).
  XpbdClothStepper(const ClothModel& model, const ClothParams& params);

  int vertexCount() const { return vertexCount_; }
  /// @brief Substeps per step() (params.xpbdSubsteps); >= 1.
  int substeps() const { return substeps_; }
  void setSubsteps(int substeps);
  /// @brief Gauss-Seidel sweeps per substep (params.xpbdIterations); >= 1.
  int iterations() const { return iterations_; }
  void setIterations(int iterations);

  /// @brief 1/m_i of the model's vertices, 0 where pinned[i] != 0 (@p pinned empty:
  /// nothing pinned).
  static std::vector<float> inverseMasses(const ClothModel& model,
                                          const std::vector<char>& pinned = {});

  /// @brief Advances @p state by one step of @p dt (substeps() substeps of dt /
  /// substeps()) under gravity @p gravity (m/s^2, w lane ignored), with inverse masses
  /// @p invMass (0 = pinned: moves with its own velocity). state.fExt is F_m (N).
  /// Returns false, leaving the state as computed, as soon as a substep ends with a
  /// non-finite position or velocity, or when the step began with one (or with a
  /// non-finite F_m); failedSubstep() says which and previousPositions() holds that
  /// substep's start (for a non-finite input: the input positions). Throws
  /// std::invalid_argument for a size mismatch or dt <= 0.
  [[nodiscard]] bool step(ClothState& state, float dt, const std::vector<float>& invMass,
                          const Vec4f& gravity) {
    XpbdNoHooks none;
    return step(state, dt, invMass, gravity, none);
  }
  /// @brief The same, with @p hooks called in every substep (XpbdNoHooks).
  template <class Hooks>
  [[nodiscard]] bool step(ClothState& state, float dt, const std::vector<float>& invMass,
                          const Vec4f& gravity, Hooks& hooks);

  /// @brief Positions at the start of the last substep (with state.x the segment each
  /// vertex moved along in it).
  const std::vector<Vec4f>& previousPositions() const { return xStart_; }
  /// @brief The substep in which the last step() failed (-1 if it succeeded).
  int failedSubstep() const { return failedSubstep_; }
  /// @brief Whether the last step() found a non-finite position, velocity or F_m in its
  /// input (then failedSubstep() is 0).
  bool failedOnInput() const { return failedOnInput_; }

  /// @brief The colourings: of the hinges (indices into the model's TorsionSprings), and of
  /// the stretch springs projected on their own (indices into StretchSprings): all of
  /// them if the model has no hinges (or w = 0), else those on no hinge's edge (the
  /// boundary), because every hinge then carries the spring on its edge
  /// (TorsionSprings::edgeSpring), projected just before it.
  const XpbdColouring& springColouring() const { return springColours_; }
  const XpbdColouring& hingeColouring() const { return hingeColours_; }
  bool hingesCarryEdgeSprings() const { return hingesCarryEdgeSprings_; }

  /// @brief The damping rate lambda (1/s) of ClothParams' reading for a step of @p dt
  /// (see the file comment): force c / m_ref, linear c, per_step -ln(1 - c) / dt.
  double dampingRate(float dt) const;

 private:
  void beginStep(const ClothState& state, float dt, const std::vector<float>& invMass);
  bool predict(ClothState& state, const Vec4f& gravity, bool checkInput);
  void solve(ClothState& state, bool compose);
  bool updateVelocities(ClothState& state, bool compose);

  int vertexCount_ = 0;
  int substeps_ = 1, iterations_ = 1;
  float stretchCompliance_ = 0.0f;  ///< 2 / k (0 springs used if k = 0)
  float torsionCompliance_ = 0.0f;  ///< 1 / w (0 hinges used if w = 0)
  DampingMode dampingMode_ = DampingMode::kForce;
  float damping_ = 0.0f, vertexMassRef_ = 1.0f;

  // Constraints laid out colour by colour (position p of the colouring's order).
  XpbdColouring springColours_, hingeColours_;
  std::vector<int> sV0_, sV1_;
  std::vector<float> sRest_;
  std::vector<int> hV_[4];
  std::vector<float> hRest_;
  std::vector<float> hEdgeRest_, hEdgeOn_;  ///< the hinge's edge spring: L, and 1 (0: none)
  bool hingesCarryEdgeSprings_ = false;
  std::vector<float> springLambda_, hingeLambda_, edgeLambda_;  ///< when iterations_ > 1

  // Per-step values and scratch (allocated once).
  std::vector<Vec4f> xStart_, xPred_, dx_;  ///< substep start, x~, corrections
  std::vector<char> partOk_;
  const float* invMass_ = nullptr;
  float h_ = 0.0f, keep_ = 1.0f;
  int parts_ = 1, threads_ = 1, substepsThisStep_ = 1;
  int failedSubstep_ = -1;
  bool failedOnInput_ = false;
};

template <class Hooks>
bool XpbdClothStepper::step(ClothState& state, float dt, const std::vector<float>& invMass,
                            const Vec4f& gravity, Hooks& hooks) {
  beginStep(state, dt, invMass);
  XpbdSubstep sub;
  sub.count = substepsThisStep_;
  sub.h = h_;
  sub.start = xStart_.data();
  sub.invMass = invMass_;
  for (int s = 0; s < substepsThisStep_; ++s) {
    sub.index = s;
    const bool inputOk = predict(state, gravity, s == 0);
    // Without a position hook the solved positions are written in the velocity pass.
    constexpr bool kCompose = !std::is_same_v<Hooks, XpbdNoHooks>;
    solve(state, kCompose);
    hooks.projectPositions(sub, state);
    const bool ok = updateVelocities(state, !kCompose) && inputOk;
    if (!ok) {
      failedSubstep_ = s;
      failedOnInput_ = !inputOk;
      return false;
    }
    hooks.afterSubstep(sub, state);
  }
  return true;
}

}  // namespace simulcap
