#pragma once
/// @file ClothKernels.h
/// @brief The per-step hot loops over flat arrays, each on an index range [begin, end)
/// so that a caller can split them into blocks over threads. The formulas are the ones of
/// ClothForces.h. One step is
///
///   1. element pass (any order, in parallel): every TorsionSpring, together with the
///      StretchSpring on its edge, and every other (boundary) StretchSpring computes its
///      forces and writes each vertex's share into that vertex's own entry (ClothIncidence:
///      the entries of a vertex are contiguous);
///   2. vertex pass (in parallel): every vertex GATHERS (sums) its contiguous run of
///      entries, adds gravity, F_m and damping, and integrates (symplectic Euler) into a
///      second position buffer.
///
/// No entry is written twice and no vertex writes another's data, so there are no atomics
/// and the result does not depend on the thread count or on how the ranges are split: all
/// arithmetic is element-wise IEEE (+ - * / sqrt, no fused multiply-add), which rounds the
/// same in a vector lane, a scalar tail or another vector width.

#include "cloth/ClothModel.h"
#include "cloth/ClothState.h"

namespace simulcap {

/// @brief Free stretching springs (ClothIncidence::freeSprings, positions [begin, end) of
/// that list: the springs on no hinge's edge): F = (k/2)(1 - L/l)(x_1 - x_0) on end 0 and
/// -F on end 1, written to entries incidence.freeSpringEntry of @p forces (w lane 0).
void evalStretchSprings(const StretchSprings& springs, const ClothIncidence& incidence,
                        const Vec4f* x, float k, int begin, int end, Vec4f* forces);

/// @brief Torsion springs [begin, end) together with the stretching spring on each one's
/// edge: F_j = -w wrap(alpha - alpha0) grad_j alpha on the hinge's vertex j (0, 1 edge;
/// 2, 3 wings), plus (k/2)(1 - L/l) e on vertex 0 and its negation on vertex 1, written to
/// entries incidence.hingeEntry.
/// With the lever floor the gradient is scaled by lambda = min(1, |N1|^2 / f1, |N2|^2 / f2), f = leverFloorSq times the rest
/// |N|^2 (the torque-free lever floor of ClothForces.h).
void evalTorsionSprings(const TorsionSprings& hinges, const ClothIncidence& incidence,
                        const Vec4f* x, float k, float w, float leverFloorSq, int begin,
                        int end, Vec4f* forces);

/// @brief Everything the vertex pass reads and writes.
struct VertexPassData {
  const int* rowBegin;     ///< ClothIncidence::rowBegin
  const Vec4f* forces;     ///< the entries written by the element pass
  const Vec4f* x;          ///< positions at the start of the step
  Vec4f* v;                ///< velocities, updated in place
  const Vec4f* fExt;       ///< F_m
  const float* mass;       ///< m_i (weight m_i g)
  const float* invMassDt;  ///< dt / m_i, 0 for pinned vertices
  const float* dampForce;  ///< c_i of F = -c_i v ("force" damping), else 0
  const float* keep;       ///< velocity factor after the step (1 - c dt, 1 - c or 1)
  Vec4f gravity;           ///< g (m/s^2), w lane 0
  float dt;
  Vec4f* xOut;  ///< positions at the end of the step
};

/// @brief Vertices [begin, end): F = sum of the vertex's entries + m_i g + F_m;
/// v = (v + (dt/m_i)(F - c_i v)) * keep_i; x' = x + dt v. Returns false if a position or
/// velocity it wrote is NaN or infinite.
bool integrateVertices(const VertexPassData& d, int begin, int end);

}  // namespace simulcap
