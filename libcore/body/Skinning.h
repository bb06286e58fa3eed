#pragma once
/// @file Skinning.h
/// @brief Linear blend skinning with analytic Jacobians: the tracker's hot path (called
/// many times per Gauss-Newton iteration). One-time setup (SkinningModel::prepare, one
/// SkinningWorkspace per thread) is separate from the per-call skinBody, which allocates
/// nothing.
///
/// Model (BodyModel.h), vertex i with influences (j_s, w_s), s < 4, sum_s w_s = 1 (the
/// float weights are renormalised in double by prepare, so the sum is 1 to 1e-16):
///
///   v_rest_i = T_i + S_i beta                      S_i: the 3 x S rows of vertex i
///   J_k      = (R T)_k + (R S)_k beta              R S precomputed (3 x S per joint)
///   Q_0 = Rot(theta_0),     Q_k = Q_p Rot(theta_k) world rotations, p = parent(k)
///   p_0 = J_0 + t,          p_k = p_p + Q_p (J_k - J_p)   posed joint positions
///   A_k = [Q_k | p_k - Q_k J_k]                    rest -> posed (Kinematics' G_k [I | -J_k])
///   x_is = A_{j_s} v_rest_i,    v_i = sum_s w_s x_is
///
/// Pose Jacobian. Parametrisation: per joint k a small rotation delta_k in WORLD axes,
/// left-multiplied onto the joint's world rotation and pivoting about its posed position:
///
///   Q_k <- Rot(delta_k) Q_k,   i.e.   Rot(theta_k) <- Rot(Q_p^T delta_k) Rot(theta_k)
///
/// This moves every transform of the subtree of k (k included) to
/// p_k + Rot(delta_k) (A_j x - p_k), so at delta = 0
///
///   d v_i / d delta_k = -[r_ik]x,    r_ik = sum_{s: j_s in subtree(k)} w_s (x_is - p_k)
///
/// (the vertex moves by delta_k x r_ik; r_ik is stored, 3 numbers, not the 3x3 block).
/// It is nonzero only for k in chain(i), the union of the ancestors-or-self of the
/// vertex's influencing joints (9 joints for a vertex bound to a hand alone; 7.8 on
/// average in the benchmark body).
/// Relation to the axis-angle parameters: d Rot(theta) = Rot(J_l(theta) d theta) Rot(theta)
/// to first order, so delta_k = Q_p J_l(theta_k) d theta_k and
/// d v_i / d theta_k = -[r_ik]x Q_p J_l(theta_k) (rotationIncrementPerAxisAngle gives
/// Q_p J_l(theta_k)); applyPoseIncrement applies a Gauss-Newton step to a BodyPose.
///
/// Translation: d v_i / d t = I_3 for every vertex (the weights sum to 1): not stored.
///
/// Shape Jacobian (through both v_rest and the joints):
///   P_0 = (R S)_0,   P_k = P_p + Q_p ((R S)_k - (R S)_p)     (= d p_k / d beta)
///   C_k = P_k - Q_k (R S)_k,   d v_i / d beta = (sum_s w_s Q_{j_s}) S_i + sum_s w_s C_{j_s}
///
/// Layout of the results in SkinningWorkspace (flat, double):
///   vertices        3n:            x0 y0 z0 x1 ...
///   rotationLevers  3 * chain nnz: r_ik of the c-th chain joint of vertex i at
///                   3 * (model.chainOffsets[i] + c), joint model.chainJoints[...]
///   shapeJacobian   n * 3 * S:     vertex i's 3 x S block row-major at 3 * S * i, so a
///                   Ceres residual row copies one contiguous row.
/// The dense 3 x (72 + 3 + S) block of vertex i (columns: delta_0..delta_23, t, beta,
/// the order of BodyPose::toVector plus shape) is written by denseVertexJacobian.
///
/// Threads: vertices are split with TBB when n >= 4096 and the workspace's `parallel` is
/// true (the default); every vertex is computed independently (no reductions), so results
/// do not depend on the thread count or on `parallel`. A caller that is itself
/// multi-threaded (a solver evaluating residual blocks on its own threads, each with its
/// own workspace) sets `parallel = false` on those workspaces: skinBody then runs on the
/// calling thread only and never nests TBB workers under the solver's threads.
///
/// Surfaces bound to the body by weights (a garment, the dressed surface) are posed with
/// the same transforms and kernel by poseBoundSurface (BoundSurface.h).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "body/BodyModel.h"
#include "body/Kinematics.h"
#include "body/Skeleton.h"

namespace simulcap {

/// @brief LBS influences and Jacobian sparsity of a set of skinned points (the body's
/// vertices in SkinningModel, a bound surface's in BoundSurface). Influences are compacted
/// per point (zero weights dropped): slots 0..influenceCount-1 of 4 * i .. 4 * i + 3.
struct SkinInfluences {
  std::vector<std::uint8_t> influenceCount;   ///< n
  std::vector<std::uint8_t> influenceJoints;  ///< 4n
  std::vector<double> influenceWeights;       ///< 4n
  /// Jacobian sparsity (CSR over points): chain(i) = chainJoints[chainOffsets[i] ..
  /// chainOffsets[i + 1]), ascending joint index (parents before children).
  std::vector<std::int32_t> chainOffsets;  ///< n + 1
  std::vector<std::uint8_t> chainJoints;
  std::vector<std::uint8_t> chainMasks;  ///< bit s: influence slot s is in subtree(k)
  std::vector<double> chainWeights;      ///< sum of the weights of those slots

  /// @brief Appends one point with influences (joints[s], weights[s]), s < 4: slots with
  /// weight <= 0 are dropped, the others divided by the sum of all four in double (float
  /// weights sum to 1 only within ~1e-7, which would make LBS move a point by (sum w) t
  /// instead of t), and the point's chain entries are built. No validation: callers check
  /// joints < 24, finite weights >= 0 summing to about 1.
  void appendPoint(const std::array<int, kMaxInfluences>& joints,
                   const std::array<double, kMaxInfluences>& weights);

  /// @brief Number of joints whose rotation moves point @p i.
  int chainLength(int i) const { return chainOffsets[i + 1] - chainOffsets[i]; }
  /// @brief Total number of (point, joint) chain entries.
  int chainEntryCount() const { return chainOffsets.empty() ? 0 : chainOffsets.back(); }
};

/// @brief Per-model data prepared once (double precision, flat arrays); the influences and
/// chains of the body's vertices are the SkinInfluences base.
struct SkinningModel : SkinInfluences {
  int vertexCount = 0;
  int shapeCount = 0;
  std::vector<double> templateVertices;  ///< 3n: T
  std::vector<double> shapeDirs;         ///< n x 3 x S row-major: S_i at 3 * S * i
  std::vector<double> templateJoints;    ///< 24 x 3: R T
  std::vector<double> jointShapeDirs;    ///< 24 x 3 x S row-major: (R S)_k at 3 * S * k

  /// @brief Precomputes everything shape- and pose-independent. Throws
  /// std::invalid_argument if validateBodyModel(@p model) reports a problem.
  static SkinningModel prepare(const BodyModel& model);
};

/// @brief What skinBody computes besides the posed vertices (bit flags).
enum SkinningOutputs : unsigned {
  kSkinVertices = 0u,
  kSkinPoseJacobian = 1u,   ///< rotationLevers
  kSkinShapeJacobian = 2u,  ///< shapeJacobian
  kSkinAllJacobians = 3u,
};

/// @brief The results of skinning a set of points (layout above), shared by
/// SkinningWorkspace and BoundSurfaceWorkspace.
struct SkinningResults {
  /// Threading policy. true (default): large point sets (n >= 4096) are split with TBB.
  /// false: the call runs on the calling thread only; set it on the per-thread workspaces
  /// of a solver that is itself multi-threaded (Ceres evaluating residual blocks on its own
  /// threads), so that TBB workers are not nested under the solver's threads. Results are
  /// bit-identical either way. Kept by resize.
  bool parallel = true;
  int shapeCount = 0;                  ///< S (columns of the shape Jacobian)
  std::vector<double> vertices;        ///< 3n posed points
  std::vector<double> rotationLevers;  ///< 3 per chain entry (valid if kSkinPoseJacobian)
  std::vector<double> shapeJacobian;   ///< n x 3 x S (valid if kSkinShapeJacobian)
  unsigned computed = 0;               ///< SkinningOutputs of the last call

  /// @brief Posed point @p i of the last call.
  Eigen::Map<const Eigen::Vector3d> vertex(int i) const {
    return Eigen::Map<const Eigen::Vector3d>(vertices.data() + 3 * i);
  }
  /// @brief r_ik of chain entry @p entry (chainOffsets[i] + c).
  Eigen::Map<const Eigen::Vector3d> lever(int entry) const {
    return Eigen::Map<const Eigen::Vector3d>(rotationLevers.data() + 3 * entry);
  }
  /// @brief d v_i / d delta_k = -[r_ik]x for chain entry @p entry.
  Eigen::Matrix3d rotationJacobian(int entry) const;
  /// @brief d v_i / d beta (3 x S) of point @p i.
  Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> vertexShapeJacobian(
      int i) const {
    return {shapeJacobian.data() + 3 * static_cast<Eigen::Index>(shapeCount) * i, 3, shapeCount};
  }

 protected:
  /// @brief Sizes the result buffers for @p points points, @p chainEntries chain entries
  /// and @p shapes shape coefficients; computed = 0.
  void resizeResults(int points, int chainEntries, int shapes);
};

/// @brief Buffers reused across calls (one per thread calling skinBody concurrently; see
/// SkinningResults::parallel for the threading policy of such threads).
struct SkinningWorkspace : SkinningResults {
  // Shape state: recomputed only when the shape coefficients change.
  Eigen::VectorXd shape;             ///< beta of restVertices / restJoints
  std::vector<double> restVertices;  ///< 3n: v_rest(beta)
  JointPositions restJoints;         ///< J(beta)
  bool shapeValid = false;
  // Pose state of the last skinBody call.
  bool posed = false;  ///< the pose state below is skinBody's (false after resize / a new shape)
  std::array<Eigen::Matrix3d, kJointCount> jointRotations;  ///< Q_k
  JointPositions jointPositions;                            ///< p_k
  std::vector<double> skinTransforms;                       ///< 24 x 12: A_k row-major 3 x 4
  /// 24 x 3 x S: C_k row-major (+ a zero block); valid if computed has kSkinShapeJacobian.
  std::vector<double> jointShapeTerms;
  std::vector<double> jointPositionShapeJacobians;  ///< 24 x 3 x S: P_k row-major (ditto)

  SkinningWorkspace() = default;
  /// @brief Allocates every buffer for @p model (the only allocation).
  explicit SkinningWorkspace(const SkinningModel& model) { resize(model); }
  /// @brief Allocates every buffer for @p model and invalidates the shape cache (keeps
  /// `parallel`).
  void resize(const SkinningModel& model);
};

/// @brief Shaped rest vertices and joints into @p ws (v_rest = T + S beta, J = RT + RS beta);
/// does nothing if @p shape equals the cached one (otherwise the pose state and results of
/// an earlier skinBody are marked stale: posed = false, computed = 0). An empty @p shape
/// means beta = 0.
void shapeBody(const SkinningModel& model, const Eigen::Ref<const Eigen::VectorXd>& shape,
               SkinningWorkspace& ws);

/// @brief Posed vertices of @p pose and @p shape into @p ws.vertices, plus the Jacobians
/// requested in @p outputs (SkinningOutputs bits). @p ws must have been resized for
/// @p model; no allocation. Throws std::invalid_argument if @p shape has neither 0 nor
/// model.shapeCount entries.
void skinBody(const SkinningModel& model, const BodyPose& pose,
              const Eigen::Ref<const Eigen::VectorXd>& shape, SkinningWorkspace& ws,
              unsigned outputs = kSkinVertices);

/// @brief Writes vertex @p i's dense Jacobian (3 x (72 + 3 + S), row-major, @p out must
/// have that size): columns 3k..3k+2 = d/d delta_k (zero outside chain(i)), 72..74 = d/d t
/// (= I), 75.. = d/d beta. Needs the last skinBody call with kSkinAllJacobians.
void denseVertexJacobian(const SkinningModel& model, const SkinningWorkspace& ws, int i,
                         Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> out);

/// Internal: the pieces skinBody shares with poseBoundSurface (BoundSurface.h); they check
/// nothing beyond what is stated, so call the public functions instead.
namespace skinning_detail {

/// @brief The LBS kernel: points with @p influences at rest positions @p rest (3 per
/// point), posed with the transforms of @p ws (its last skinBody call), into @p out (sized
/// for them), plus the Jacobians in @p outputs: the levers r_ik and
/// d v_i / d beta = (sum_s w_s Q_{j_s}) S_i + sum_s w_s C_{j_s}, whose first term is there
/// only if @p restShapeDirs (n x 3 x S: S_i = d rest_i / d beta) is not null. Points are
/// split with TBB if out.parallel and n >= 4096. @p ws and @p out may be the same object.
void skinPoints(const SkinInfluences& influences, const double* rest,
                const double* restShapeDirs, const SkinningWorkspace& ws, unsigned outputs,
                SkinningResults& out);

/// @brief The dense 3 x (72 + 3 + S) Jacobian of point @p i of @p results (layout of
/// denseVertexJacobian). Throws std::invalid_argument, prefixed with @p caller, if @p out
/// has the wrong column count or @p results lacks the Jacobians.
void denseJacobian(const SkinInfluences& influences, const SkinningResults& results, int i,
                   Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> out,
                   const char* caller);

}  // namespace skinning_detail

/// @brief SO(3)'s left Jacobian J_l(w) = I + (1 - cos a)/a^2 [w]x + (a - sin a)/a^3 [w]x^2
/// (a = |w|): Rot(w + dw) = Rot(J_l(w) dw) Rot(w) to first order.
Eigen::Matrix3d so3LeftJacobian(const Eigen::Vector3d& w);

/// @brief The world rotations Q_k of @p pose's joints: Q_root = Rot(theta_root),
/// Q_k = Q_parent(k) Rot(theta_k) (what skinBody stores in SkinningWorkspace::jointRotations).
std::array<Eigen::Matrix3d, kJointCount> jointWorldRotations(const BodyPose& pose);

/// @brief Q_parent(k) J_l(theta_k) of @p pose: maps d theta_k to the world increment
/// delta_k, so d v_i / d theta_k = rotationJacobian(entry) * this. Depends on @p pose only
/// (not on what a workspace skinned last, as a solver's trial steps would get wrong).
Eigen::Matrix3d rotationIncrementPerAxisAngle(const BodyPose& pose, int joint);

/// @brief Applies a step @p delta (75 numbers: delta_0..delta_23 in world axes as above,
/// then the translation step) to @p pose, linearised at @p pose itself (its own world
/// rotations Q, computed here): theta_k <- log(Rot(Q_p^T delta_k) Rot(theta_k)), t <- t +
/// delta_t. To first order the vertices move by the dense Jacobian at @p pose times delta.
void applyPoseIncrement(const double* delta, BodyPose& pose);

}  // namespace simulcap
