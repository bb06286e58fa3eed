#pragma once
/// @file BoundSurface.h
/// @brief A surface bound to the body by skin weights (a garment, the dressed surface):
/// posed with the body's joint transforms, with analytic pose and shape Jacobians, for the
/// tracker's data terms. One-time setup (BoundSurface::prepare, one BoundSurfaceWorkspace
/// per thread) is separate from the per-call poseBoundSurface, which allocates nothing.
///
/// Vertex i has a fixed rest position x_i in the body's rest frame (the frame of the
/// shaped rest joints J(beta)) and up to 4 influences (j_s, w_s), sum_s w_s = 1
/// (renormalised in double by prepare). With A_k = [Q_k | p_k - Q_k J_k] from the last
/// skinBody call (SkinningWorkspace::skinTransforms; notation of Skinning.h):
///
///   x_is = A_{j_s} x_i,    v_i = sum_s w_s x_is
///
/// Pose Jacobian (world-axis increments delta_k of Skinning.h, same levers):
///
///   d v_i / d delta_k = -[r_ik]x,    r_ik = sum_{s: j_s in subtree(k)} w_s (x_is - p_k)
///
/// nonzero only for k in chain(i) (BoundSurface's chain CSR, built as SkinningModel's);
/// d v_i / d t = I_3 (not stored).
///
/// Shape Jacobian: the rest positions x_i do not move with beta, only the joints do, so
/// of skinBody's two terms only the joint one remains:
///
///   d v_i / d beta = sum_s w_s C_{j_s},    C_k = P_k - Q_k (R S)_k
///                                          (SkinningWorkspace::jointShapeTerms)
///
/// Layout of BoundSurfaceWorkspace: that of SkinningWorkspace's results (Skinning.h),
/// with the surface's chainOffsets / chainJoints. denseBoundVertexJacobian writes the dense
/// 3 x (72 + 3 + S) block (columns delta_0..delta_23, t, beta).
///
/// Threads: as skinBody (split with TBB when n >= 4096 and out.parallel; set
/// out.parallel = false on the per-thread workspaces of a multi-threaded solver).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "body/Skinning.h"

namespace simulcap {

/// @brief A bound surface prepared once: rest positions plus the SkinInfluences base
/// (compacted influences, chain CSR: chainOffsets, chainJoints, chainMasks, chainWeights).
struct BoundSurface : SkinInfluences {
  int vertexCount = 0;
  std::vector<double> restVertices;  ///< 3n: x_i in the body's rest frame

  /// @brief Validates and prepares a surface: @p restVertices 3n (x0 y0 z0 x1 ...),
  /// @p joints and @p weights 4 per vertex (slot s of vertex i at 4 i + s; zero-weight
  /// slots are dropped). Throws std::invalid_argument naming the vertex and the problem:
  /// array sizes, a non-finite rest position, a joint >= 24 (in any slot), a non-finite or
  /// negative weight, weights not summing to 1 within 1e-4 (kBodyWeightSumTolerance).
  static BoundSurface prepare(const std::vector<double>& restVertices,
                              const std::vector<std::uint8_t>& joints,
                              const std::vector<double>& weights);
  /// @brief The same from one Eigen vector per vertex.
  static BoundSurface prepare(const std::vector<Eigen::Vector3d>& restVertices,
                              const std::vector<std::uint8_t>& joints,
                              const std::vector<double>& weights);

  /// @brief Rest position x_i of vertex @p i.
  Eigen::Map<const Eigen::Vector3d> restVertex(int i) const {
    return Eigen::Map<const Eigen::Vector3d>(restVertices.data() + 3 * i);
  }
};

/// @brief Results of poseBoundSurface (vertices, rotationLevers, shapeJacobian, computed,
/// parallel: SkinningResults), one per thread posing surfaces concurrently.
struct BoundSurfaceWorkspace : SkinningResults {
  BoundSurfaceWorkspace() = default;
  /// @brief Allocates every buffer for @p surface and @p shapeCount shape coefficients.
  BoundSurfaceWorkspace(const BoundSurface& surface, int shapeCount) {
    resize(surface, shapeCount);
  }
  /// @brief Allocates every buffer (the only allocation; keeps `parallel`).
  void resize(const BoundSurface& surface, int shapeCount);
};

/// @brief Poses @p surface with the transforms of the last skinBody(@p model, ..., @p ws)
/// call into @p out.vertices, plus the Jacobians requested in @p outputs (SkinningOutputs
/// bits: levers r_ik, shape Jacobian). No allocation. Throws std::invalid_argument if
/// @p ws was not posed by skinBody for @p model, if @p out is not sized for @p surface and
/// model.shapeCount, or if kSkinShapeJacobian is asked for but that skinBody call did not
/// compute the shape terms C_k (it must have been asked for kSkinShapeJacobian too; the
/// pose Jacobian needs nothing beyond the transforms).
void poseBoundSurface(const SkinningModel& model, const SkinningWorkspace& ws,
                      const BoundSurface& surface, BoundSurfaceWorkspace& out,
                      unsigned outputs = kSkinVertices);

/// @brief Writes vertex @p i's dense Jacobian (3 x (72 + 3 + S), row-major; @p jac must have
/// that size): columns 3k..3k+2 = d/d delta_k (zero outside chain(i)), 72..74 = d/d t (= I),
/// 75.. = d/d beta. Needs the last poseBoundSurface call with kSkinAllJacobians.
void denseBoundVertexJacobian(
    const BoundSurface& surface, const BoundSurfaceWorkspace& out, int i,
    Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> jac);

}  // namespace simulcap
