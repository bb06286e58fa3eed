#pragma once
/// @file ClothSolver.h
/// @brief The paper's force-based mass-spring cloth simulation (Sec. 4.2.1): per step,
/// "1) Resultant Force Calculation" (stretching and torsion springs, gravity along the
/// inverse floor normal, the external force F_m, damping), "2) Vertex Position Update"
/// (explicit symplectic Euler) and "3) Collision Handling" (a hook, ClothHooks.h).
///
///   F_i = sum_springs F_s + sum_hinges F_t + m_i g + F_m,i - c_i v_i
///   v_i <- (v_i + dt F_i / m_i) * keep_i          (keep_i: the velocity-scaling dampings)
///   x_i <- x_i + dt v_i                             (the new velocity: symplectic Euler)
///
/// Pinned vertices have 1/m = 0: they keep their velocity, which is 0 (fixed) or the
/// kinematic velocity that takes them to a target over one frame (pinTo).
///
/// Threads: the calling TBB arena (use tbb::task_arena or tbb::global_control to choose
/// the count); results are bit-identical for any thread count. Each step splits the
/// vertices, and the hinges and springs alike, into one contiguous part per thread and
/// runs both passes with the same static part-to-thread mapping, so a thread mostly reads
/// the force entries it wrote itself (with load-balancing partitioners the entries
/// travel between cores every step and two threads are no faster than one).

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cloth/ClothHooks.h"
#include "cloth/ClothModel.h"
#include "cloth/ClothParams.h"
#include "cloth/ClothState.h"

namespace simulcap {

/// @brief NaN or infinity in the cloth state: the run stops and names where.
class ClothDivergedError : public std::runtime_error {
 public:
  ClothDivergedError(const std::string& message, long frame, long step, int vertex)
      : std::runtime_error(message), frame_(frame), step_(step), vertex_(vertex) {}
  long frame() const { return frame_; }  ///< 0-based frame, -1 outside advanceFrame
  long step() const { return step_; }    ///< step within the frame (or total, outside)
  int vertex() const { return vertex_; }

 private:
  long frame_, step_;
  int vertex_;
};

/// @brief Mechanical energy (J), for tests and diagnostics. F_m does no bookkeeping here.
struct ClothEnergy {
  double kinetic = 0.0;  ///< sum m_i |v_i|^2 / 2 (pinned vertices included)
  double stretch = 0.0;  ///< sum (k/4)(l - L)^2
  double torsion = 0.0;  ///< sum w d_alpha^2 / 2
  double gravity = 0.0;  ///< -sum m_i g . x_i
  double total() const { return kinetic + stretch + torsion + gravity; }
};

class XpbdClothStepper;

/// With integrator "xpbd" a step of dt is XpbdClothStepper's (ClothXpbd.h): its substeps
/// run inside step(), so hooks and pins see the same step protocol for both schemes.
class ClothSolver {
 public:
  /// @brief Starts at rest: positions = rest positions, velocities and F_m zero, gravity
  /// along -z, nothing pinned. Throws UsageError for invalid @p params.
  ClothSolver(ClothModel model, const ClothParams& params);
  ~ClothSolver();
  ClothSolver(ClothSolver&&) noexcept;

  /// @brief The setup (rest state, springs, hinges, masses).
  const ClothModel& model() const { return model_; }
  /// @brief The constants the solver runs with.
  const ClothParams& params() const { return params_; }
  /// @brief Number of cloth vertices.
  int vertexCount() const { return model_.vertexCount(); }

  // --- State ------------------------------------------------------------------------
  /// @brief Direct access for hooks (see ClothHooks.h for the buffer lifetime).
  ClothState& state() { return state_; }
  const ClothState& state() const { return state_; }
  /// @brief Current position of vertex @p v.
  Vec3f position(int v) const { return toVec3(state_.x[v]); }
  /// @brief Current velocity of vertex @p v.
  Vec3f velocity(int v) const { return toVec3(state_.v[v]); }
  /// @brief Moves a vertex (no velocity change). A pinned vertex stays pinned there.
  void setPosition(int v, const Vec3f& p);
  /// @brief Sets the velocity of a free vertex (pinned vertices keep theirs: 0, or the
  /// kinematic velocity of pinTo).
  void setVelocity(int v, const Vec3f& vel);
  /// @brief All positions as 3-vectors.
  std::vector<Vec3f> positions() const;
  /// @brief Sets all positions (size must match; std::invalid_argument otherwise).
  void setPositions(const std::vector<Vec3f>& p);
  /// @brief The current cloth surface: positions with the model's faces.
  TriMesh mesh() const;

  /// @brief Positions at the start of the last step (valid from its end until the next
  /// step begins): with state().x the segment each vertex moved along in that step, for
  /// continuous collision detection in an afterStep hook, without a copy.
  const std::vector<Vec4f>& previousPositions() const;

  // --- Gravity ----------------------------------------------------------------------
  /// @brief Gravity acts along @p direction (normalised here; the pipeline passes the
  /// inverse floor normal, Sec. 4.2.1) with magnitude params().gravity.
  void setGravityDirection(const Vec3f& direction);
  /// @brief The gravity vector g (m/s^2).
  Vec3f gravity() const { return toVec3(gravity_); }

  // --- External force F_m -----------------------------------------------------------
  /// @brief Replaces F_m of one vertex.
  void setExternalForce(int v, const Vec3f& f) { state_.fExt[v] = toVec4(f); }
  /// @brief Replaces F_m of all vertices (size must match).
  void setExternalForces(const std::vector<Vec3f>& f);
  /// @brief F_m,i *= weights[i] (e.g. the smooth blending weight psi of Sec. 4.2.2).
  void scaleExternalForces(const std::vector<float>& weights);
  /// @brief F_m = 0 everywhere.
  void clearExternalForces();

  // --- Pins -------------------------------------------------------------------------
  /// @brief Fixes a vertex where it is now (velocity 0, unaffected by forces).
  void pin(int v);
  /// @brief Pins a vertex and moves it kinematically, in a straight line at constant
  /// velocity, from where it is to @p target over the next frame (stepsPerFrame steps);
  /// it is exactly at @p target after advanceFrame and then stays fixed.
  void pinTo(int v, const Vec3f& target);
  /// @brief Releases a pinned vertex where it is, with its current velocity.
  void unpin(int v);
  /// @brief Whether vertex @p v is pinned (fixed or kinematic).
  bool isPinned(int v) const { return pinned_[v] != 0; }

  // --- Velocities -------------------------------------------------------------------
  /// @brief Copies all velocities, e.g. before the depth-fitting steps (Sec. 4.2.2).
  VelocitySnapshot saveVelocities() const { return {state_.v}; }
  /// @brief Restores the copy, so the fitting displacement leaves no extra velocity.
  void restoreVelocities(const VelocitySnapshot& snapshot);

  // --- Stepping ---------------------------------------------------------------------
  /// @brief One time step of params().dt with the configured integrator. Throws
  /// ClothDivergedError naming the frame, step and vertex if the state stops being finite.
  void step() { step(nullptr, nullptr); }
  /// @brief The vertex-range callback of step(): fn(ctx, begin, end, x, v) after each part
  /// of the vertex pass (ClothHooks.h, afterStepRange).
  using VertexRangeFn = void (*)(void* ctx, int begin, int end, Vec4f* x, Vec4f* v);
  /// @brief step() calling @p fn with @p ctx after each part of the symplectic-Euler vertex
  /// pass (not called by the XPBD integrator).
  void step(VertexRangeFn fn, void* ctx);
  /// @brief params().stepsPerFrame steps with no hooks.
  void advanceFrame() {
    NoClothHooks none;
    advanceFrame(none);
  }
  /// @brief One frame of steps with @p hooks called around each step (ClothHooks.h).
  template <class Hooks>
  void advanceFrame(Hooks& hooks);

  /// @brief Body interpolation factor after step @p step of a frame: (step + 1) / steps.
  float bodyAlpha(int step) const {
    return static_cast<float>(step + 1) / static_cast<float>(params_.stepsPerFrame);
  }
  /// @brief Frames completed by advanceFrame.
  long framesDone() const { return frame_; }
  /// @brief Steps completed (in frames or alone).
  long stepsDone() const { return totalSteps_; }

  /// @brief Spring evaluations per step (stretch + torsion), for throughput counters.
  long springsPerStep() const {
    return model_.stretchSprings().size() + model_.torsionSprings().size();
  }

  /// @brief Kinetic, stretch, torsion and gravitational energy of the current state.
  ClothEnergy energy() const;

 private:
  void beginFrameInternal();
  void endFrameInternal();
  void stepSymplecticEuler(VertexRangeFn fn, void* ctx);
  void updateVertexCoefficients(int v);
  [[noreturn]] void throwDiverged(const std::vector<Vec4f>& xBefore) const;

  ClothModel model_;
  ClothParams params_;
  ClothState state_;
  Vec4f gravity_ = Vec4f::Zero();

  // Per-vertex integration coefficients (see VertexPassData).
  std::vector<float> invMassDt_, dampForce_, keep_;
  std::vector<char> pinned_;
  std::vector<int> kinematic_;  ///< vertices moving to pinTarget_ this frame
  std::vector<Vec4f> pinTarget_;

  // Per-step scratch, allocated once.
  std::vector<Vec4f> forces_;  ///< per-vertex force entries (ClothIncidence)
  std::vector<Vec4f> xNext_;
  std::vector<char> partOk_;

  // XPBD (integrator "xpbd"): the stepper and 1/m with 0 for pinned vertices.
  std::unique_ptr<XpbdClothStepper> xpbd_;
  std::vector<float> invMass_;

  long frame_ = 0;        ///< frames completed
  long totalSteps_ = 0;   ///< steps completed
  int stepInFrame_ = -1;  ///< -1 outside advanceFrame
};

template <class Hooks>
void ClothSolver::advanceFrame(Hooks& hooks) {
  beginFrameInternal();
  hooks.beginFrame(*this);
  for (int s = 0; s < params_.stepsPerFrame; ++s) {
    stepInFrame_ = s;
    hooks.beforeStep(*this, s);
    if constexpr (HasAfterStepRange<Hooks>::value) {
      struct Ctx {
        Hooks* hooks;
        ClothSolver* solver;
        int step;
      } ctx{&hooks, this, s};
      step(
          [](void* c, int begin, int end, Vec4f* x, Vec4f* v) {
            Ctx* k = static_cast<Ctx*>(c);
            k->hooks->afterStepRange(*k->solver, k->step, begin, end, x, v);
          },
          &ctx);
    } else {
      step();
    }
    hooks.afterStep(*this, s);
  }
  stepInFrame_ = -1;
  endFrameInternal();
  hooks.endFrame(*this);
}

}  // namespace simulcap
