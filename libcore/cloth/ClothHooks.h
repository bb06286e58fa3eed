#pragma once
/// @file ClothHooks.h
/// @brief The per-frame and per-step hook protocol of ClothSolver::advanceFrame, where
/// collisions and per-step forces plug in (paper Sec. 4.2.1, "3) Collision Handling", and
/// Sec. 4.2.2's depth-fitting force).
///
/// A hook object is passed by reference to the template ClothSolver::advanceFrame(hooks)
/// and called statically (no virtual call per step, no allocation). It provides:
///
///   void beginFrame(ClothSolver& s);
///       Once per frame, before the first step: the expensive work. The body collider
///       searches the closest body triangle of every cloth vertex (BVH or grid) and caches
///       a contact plane per vertex, expressed in the body triangle's barycentric frame so
///       that it moves with the interpolated body.
///   void beforeStep(ClothSolver& s, int step);
///       Before step `step` (0-based within the frame): may rewrite F_m in s.state().fExt
///       (the depth-fitting force depends on the current positions).
///   void afterStep(ClothSolver& s, int step);
///       After the positions were integrated: resolve collisions on s.state().x and
///       s.state().v. The body is at interpolation factor s.bodyAlpha(step) = (step + 1) /
///       stepsPerFrame between the previous and the current frame. Static body collision:
///       project a vertex that lies behind its cached plane back onto it and remove the
///       inward normal velocity (friction optional); re-search when a vertex leaves its
///       cached neighbourhood. Cloth-cloth: CCD (Provot 1997) between
///       s.previousPositions() (the step's start) and the new positions, vertex-triangle
///       and edge-edge, then a velocity update for the corrected vertices.
///   void endFrame(ClothSolver& s);
///       After the last step.
///
/// Optionally, a hook whose per-step work is independent per vertex (the body collider)
/// also provides
///
///   void afterStepRange(ClothSolver& s, int step, int begin, int end, Vec4f* x, Vec4f* v);
///       Called by the symplectic-Euler vertex pass for each of its parts right after that
///       part's vertices [begin, end) were integrated, with their new positions x and
///       velocities v (the solver's buffers, indexed by vertex), on the thread that
///       integrated them: the data is still in its cache and no second parallel pass is
///       needed. afterStep is still called after the step; a hook that did its work in
///       the ranges skips it there (the XPBD integrator calls no ranges).
///
/// Pointers into s.state().x are valid for one step only (the solver double-buffers
/// positions); indices are stable.

#include <type_traits>
#include <utility>

#include "cloth/ClothState.h"

namespace simulcap {

class ClothSolver;

/// @brief Whether hook type H provides afterStepRange (see above).
template <class H, class = void>
struct HasAfterStepRange : std::false_type {};
template <class H>
struct HasAfterStepRange<H, std::void_t<decltype(std::declval<H&>().afterStepRange(
                                std::declval<ClothSolver&>(), 0, 0, 0,
                                static_cast<Vec4f*>(nullptr), static_cast<Vec4f*>(nullptr)))>>
    : std::true_type {};

/// @brief The empty hook set: plain simulation, no collisions (inlined away).
struct NoClothHooks {
  void beginFrame(ClothSolver&) {}
  void beforeStep(ClothSolver&, int) {}
  void afterStep(ClothSolver&, int) {}
  void endFrame(ClothSolver&) {}
};

/// @brief Two hook sets run in order (e.g. a force provider then a body collider).
template <class A, class B>
struct ClothHookPair {
  A& a;
  B& b;
  void beginFrame(ClothSolver& s) { a.beginFrame(s), b.beginFrame(s); }
  void beforeStep(ClothSolver& s, int i) { a.beforeStep(s, i), b.beforeStep(s, i); }
  void afterStep(ClothSolver& s, int i) { a.afterStep(s, i), b.afterStep(s, i); }
  void endFrame(ClothSolver& s) { a.endFrame(s), b.endFrame(s); }
  /// Forwards the vertex ranges to the members that take them, in order.
  template <class S = ClothSolver,
            class = std::enable_if_t<HasAfterStepRange<A>::value || HasAfterStepRange<B>::value, S>>
  void afterStepRange(S& s, int i, int begin, int end, Vec4f* x, Vec4f* v) {
    if constexpr (HasAfterStepRange<A>::value) a.afterStepRange(s, i, begin, end, x, v);
    if constexpr (HasAfterStepRange<B>::value) b.afterStepRange(s, i, begin, end, x, v);
  }
};

}  // namespace simulcap
