#pragma once
/// @file TrackingTerms.h
/// @brief The terms of the body tracker's energy (paper Eq. 1-2) as Gauss-Newton rows over
/// the 75 pose increments x = (delta_0 .. delta_23, t) of PoseIncrement.h, and the
/// correspondence searches that make them.
///
/// A point i bound to the body (a body vertex, or a bound surface's) moves to first order
/// as v_i(x) = v_i + sum_{k in chain(i)} delta_k x r_ik + t (Skinning.h), so a residual
/// a . v_i(x) - c has the row  d/d delta_k = r_ik x a,  d/d t = a.
///
///   E_data   = sum_pairs rho( n_u . (v - u) )             point-to-plane, projective pairs
///                                                         (visible vertex -> depth pixel),
///                                                         rho = Huber of scale s:
///                                                         e^2 (|e| <= s), 2 s |e| - s^2
///   E_behind = sum_pairs | v - (u - n_u sigma) |^2         Eq. 2: vertices in front of the
///                                                         depth by more than the margin
///   E_prior  = |r_prior(theta(x))|^2                       PosePrior::residual, chain rule
///                                                         of PoseLinearization
///
/// All residuals are in metres except the prior's (its units: the prior's negative
/// log-likelihood). E = l_data E_data + l_behind E_behind + l_pri E_pri (Eq. 1).

#include <Eigen/Core>
#include <vector>

#include "body/PoseIncrement.h"
#include "body/PosePrior.h"
#include "body/Skinning.h"
#include "track/DepthObservation.h"

namespace simulcap {

inline constexpr int kPoseDofs = 3 * kJointCount + 3;  ///< 72 rotation increments + t
using PoseVector = Eigen::Matrix<double, kPoseDofs, 1>;
using PoseMatrix = Eigen::Matrix<double, kPoseDofs, kPoseDofs>;

/// @brief Normal equations H x = -g of a sum of squared linearised residuals over x.
/// @brief One row w (a . J_i x + e)^2 of point i moving along a (PoseNormalEquations).
struct PointRow {
  int vertex = 0;
  Eigen::Vector3d a;
  double e = 0, w = 0;
};

/// @brief The points grouped by chain (the joints whose rotation moves them; one-time
/// setup per body): rows of points sharing a chain have non-zeros in the same columns and
/// are assembled as one dense block.
struct ChainGroups {
  std::vector<int> groupOfPoint;
  std::vector<std::vector<int>> columns;  ///< per group: its rows' columns, ascending
  static ChainGroups of(const SkinInfluences& influences);
};

struct PoseNormalEquations {
  PoseMatrix H = PoseMatrix::Zero();
  PoseVector g = PoseVector::Zero();

  void setZero();
  /// @brief Adds w (a . J_i x + e)^2: one row of point @p i moving along @p a (levers of
  /// @p results, chains of @p influences, the last skinning with kSkinPoseJacobian).
  void addPointRow(const SkinInfluences& influences, const SkinningResults& results, int i,
                   const Eigen::Vector3d& a, double e, double w);
  /// @brief Adds every row of @p rows: the sum of addPointRow() on each, computed per
  /// chain group of @p groups as one dense J^T W J (Eigen's blocked product) over the
  /// group's rows, the groups in parallel (TBB) and added in group order, so the result
  /// does not depend on the thread count.
  void addPointRows(const SkinInfluences& influences, const SkinningResults& results,
                    const struct ChainGroups& groups, const std::vector<PointRow>& rows);
  /// @brief Adds w |J_i x + e|^2 (the three rows of point @p i).
  void addPointVector(const SkinInfluences& influences, const SkinningResults& results, int i,
                      const Eigen::Vector3d& e, double w);
  /// @brief Adds w |r + J x|^2 for a dense block (J: r.size() x 75).
  void addDense(const Eigen::VectorXd& r, const Eigen::MatrixXd& J, double w);
  /// @brief The step x minimising the sum: (H + D) x = -g with Levenberg damping D_ii =
  /// damping * H_ii + 1e-12; the increments of @p frozenJoints are held at 0.
  PoseVector solve(double damping, const std::vector<int>& frozenJoints) const;
};

/// @brief The row of point @p i moving along @p a as a dense 75-vector (for tests and the
/// Ceres cross-check).
PoseVector pointRow(const SkinInfluences& influences, const SkinningResults& results, int i,
                    const Eigen::Vector3d& a);

/// @brief A projective data pair: vertex -> depth point u with normal n (world frame).
struct DataPair {
  int vertex = 0;
  Eigen::Vector3d point, normal;
};

/// @brief An interpenetration pair of Eq. 2: vertex -> target u - n sigma (world frame).
struct BehindPair {
  int vertex = 0;
  Eigen::Vector3d target;
};

/// @brief Gates of the searches (from BodyTrackParams).
struct PairGates {
  double maxDistanceM = 0.10;
  double occludedM = 0.10;
  double minNormalCos = 0.5;
  double visibilityToleranceM = 0.01;
  double behindMarginM = 0.005;
  double behindMaxM = 0.04;
  double behindSigmaM = 0.005;
  int behindSearchPx = 2;
};

/// @brief Projective data pairs: every vertex of @p vertices (world, 3n) that the z-buffer
/// @p zbuffer (camera depth per pixel, 0 = nothing; the posed surface rendered from the
/// main camera) shows, paired with the depth point at its pixel when within the distance
/// and normal gates (@p normals: the vertices' world normals, 3n) and not behind the
/// depth point's plane by more than occludedM (the body seen through clothes lies under a
/// thicker observed surface, which hides parts of it that the body alone shows, e.g. the
/// far arm at a side view: paired, they would be pulled out of hiding). @p visible, if not null,
/// receives the number of vertices the z-buffer shows (with depth at their pixel or not).
std::vector<DataPair> findDataPairs(const DepthObservation& obs, const std::vector<double>& vertices,
                                    const std::vector<double>& normals,
                                    const std::vector<float>& zbuffer, const PairGates& gates,
                                    int* visible = nullptr);

/// @brief Depth-to-model pairs (the other direction of E_data): every @p step-th depth
/// pixel paired with the nearest front-facing vertex (normal towards the camera) within
/// the distance and normal gates, found in a uniform grid of cell maxDistanceM. They pull
/// a part towards depth that no visible vertex explains (a limb started off its depth).
std::vector<DataPair> findDepthToModelPairs(const DepthObservation& obs,
                                            const std::vector<double>& vertices,
                                            const std::vector<double>& normals,
                                            const PairGates& gates, int step);

/// @brief Eq. 2's pairs: every vertex projecting onto a depth point that lies more than the
/// margin in front of it (nearer the camera than the depth) whose nearest depth point u
/// within behindSearchPx of its pixel also has it more than the margin in front of its
/// plane (n_u . (v - u) > margin; a vertex on a limb's rim may round onto the pixel of the
/// part behind it), and by no more than behindMaxM (farther in front, the vertex belongs
/// to a part misplaced over another, e.g. an arm over the torso at a side view: pulling it
/// back along the ray would push it into that part, so that is left to the data term):
/// target u - n_u sigma. Only vertices whose normal @p normals (world, 3n) passes the data
/// term's normal gate against n_u: the body poking through the surface it lies under, not
/// the rim of a limb hanging in front of another part (at a side view, the near arm's rim
/// over the torso; pulled back along the ray, it dragged the upper body 46 mm off a bare
/// body's true pose in 5 frames).
std::vector<BehindPair> findBehindPairs(const DepthObservation& obs,
                                        const std::vector<double>& vertices,
                                        const std::vector<double>& normals,
                                        const PairGates& gates);

/// @brief Huber rho(e) and its IRLS weight rho'(e) / (2 e).
double huber(double e, double scale, double* weight = nullptr);

/// @brief The prior's residual and Jacobian over x at x = 0 (component @p component, -1 =
/// the minimising one): r (d + 1), J ((d + 1) x 75, zero outside the prior's joints).
void posePriorRows(const PosePrior& prior, const PoseLinearization& lin, int component,
                   Eigen::VectorXd& r, Eigen::MatrixXd& J);

}  // namespace simulcap
