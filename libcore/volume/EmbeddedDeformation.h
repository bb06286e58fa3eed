#pragma once
/// @file EmbeddedDeformation.h
/// @brief The non-rigid refinement of the turn-around's warp (issue 15): an embedded
/// deformation (Sumner, Schmid and Pauly 2007, as DynamicFusion and DoubleFusion warp
/// their canonical volumes) on top of the body's skinning. The clothes move on the body
/// while the person turns, so skinning alone averages the garments' states into a blur.
///
/// Nodes are sampled on the canonical body every nodeSpacingM (the vertex nearest each
/// cell's centre) and carry a canonical-space translation t_j. A canonical point x bound to
/// nodes j with weights a_j moves at frame t to
///
///   x_t = A(x) (x + d(x)),   d(x) = sum_j a_j t_j,   a_j ~ exp(-|x - g_j|^2 / (2 s^2)),
///
/// A(x) = sum_k w_k M_k its skinning transform (CanonicalTsdf), g_j the node positions,
/// s = nodeSpacingM, the a_j of the nodesPerPoint nearest nodes within 2 s normalised to 1.
/// Translations only: during a turn-around the clothes' offsets are centimetres and the
/// rotations are the joints'. A node binds only points whose dominant skinning joint is
/// the node's, its parent or a child, so an arm's node does not move the torso beside it.
///
/// Per frame the translations are fitted by projective ICP: iterations times, each point
/// x_i of the fused surface is warped, projected, paired with the depth point u_i at its
/// pixel (within maxDistanceM, normals within acos(minNormalCos)), and one Gauss-Newton step
/// solves (the residual is linear in t for fixed pairs)
///
///   E(t) = sum_i rho(n_i . (x_t,i - u_i))                 (n_i the depth normal; Huber rho)
///        + l_smooth   sum_(j,k) |t_j - t_k|^2           (graph edges: nearest nodes)
///        + l_temporal sum_j |t_j - t_j^prev|^2           (the previous frame's)
///        + sum_j (l_zero + l_skin s_j) |t_j|^2            (towards the canonical state;
///                                                       s_j the node's skin share)
///
/// by preconditioned conjugate gradients, matrix-free (block-Jacobi preconditioner). All
/// terms are sums in metres squared: a point's data term weighs as much as one edge's
/// smoothness at lambda 1. Deterministic: fixed-order sums, the same result for any thread
/// count.

#include <Eigen/Core>
#include <array>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "camera/PinholeCamera.h"
#include "mesh/TriMesh.h"
#include "volume/CanonicalTsdf.h"

namespace simulcap {

class Config;

struct EmbeddedDeformationParams {
  bool enabled = true;             ///< off: skinning alone (the part-1 warp)
  double nodeSpacingM = 0.04;      ///< node sampling and the weights' s
  int nodesPerPoint = 4;           ///< nearest nodes a point binds to
  int graphNeighbours = 6;         ///< smoothness edges per node (nearest compatible nodes)
  int iterations = 3;              ///< ICP iterations per frame
  double maxDistanceM = 0.03;      ///< pairs farther apart are dropped
  double minNormalCos = 0.5;       ///< ... and those whose normals differ by more than 60 deg
  double robustScaleM = 0.01;      ///< Huber scale of the point-to-plane residual
  double lambdaSmooth = 2.0;       ///< per edge
  double lambdaTemporal = 1.0;     ///< per node
  double lambdaZero = 0.01;        ///< per node
  double lambdaSkin = 10.0;        ///< per node, times its points' skin share (added to lambdaZero)
  int maxCgIterations = 100;
  double cgTolerance = 1e-4;       ///< relative residual at which CG stops
  /// fitToSurface's points: voxels within this many voxels of the zero level set with at
  /// least this accumulated weight (about half a frame's at 2.5 m).
  double surfaceBandVoxels = 0.5;
  double surfaceMinWeight = 0.5;

  static EmbeddedDeformationParams fromConfig(const Config& config);
  /// @brief Empty when usable, else the problem naming the config key.
  std::string validate() const;
};

/// @brief A point's nodes (-1 = unused) and weights (summing to 1, or all 0: unbound).
struct NodeBinding {
  std::array<int, 4> nodes{-1, -1, -1, -1};
  std::array<float, 4> weights{};
};

/// @brief What one fit() did.
struct DeformationFitStats {
  int points = 0;              ///< surface points given
  int pairs = 0;               ///< ... paired with the depth after the fit
  double rmsBeforeM = 0;       ///< point-to-plane RMS of the first iteration's pairs at the start
  double rmsAfterM = 0;        ///< ... of the pairs found again after the last step
  int cgIterations = 0;        ///< summed over the ICP iterations
  double maxTranslationM = 0;  ///< largest |t_j| after the fit
};

class EmbeddedDeformation {
 public:
  /// @brief Nodes on @p body (canonical coordinates) with @p skin per vertex; translations 0.
  /// std::invalid_argument on sizes that differ, an empty mesh or invalid params.
  EmbeddedDeformation(const TriMesh& body, const std::vector<PointSkin>& skin,
                      const EmbeddedDeformationParams& params);

  /// @brief The bindings of canonical @p points with their skinnings @p skins.
  std::vector<NodeBinding> bind(const std::vector<Eigen::Vector3f>& points,
                                const std::vector<PointSkin>& skins) const;
  /// @brief d(x) of a point bound by @p b.
  Eigen::Vector3f displacement(const NodeBinding& b) const;
  /// @brief d(x) of every binding (TBB).
  std::vector<Eigen::Vector3f> displacements(const std::vector<NodeBinding>& bindings) const;

  /// @brief Fits the translations to one frame (see the file comment): @p points and
  /// @p normals the canonical surface (unit normals, outward), @p skins and @p bindings
  /// theirs, @p warps the 24 canonical-to-frame M_k (CanonicalTsdf::integrate's),
  /// @p depth (CV_32FC1 metres, 0 = none) and @p depthNormals (CV_32FC3 camera-frame unit
  /// normals) of @p camera. The previous translations are the temporal term's and the start.
  /// @p skinShare (or null): per point the share of its label votes that are skin; a node's
  /// zero term is lambdaZero + lambdaSkin * its points' mean share (bare skin moves with the
  /// skinning).
  DeformationFitStats fit(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                          const std::vector<PointSkin>& skins, const std::vector<NodeBinding>& bindings,
                          const std::vector<Eigen::Matrix<double, 3, 4>>& warps, const cv::Mat& depth,
                          const cv::Mat& depthNormals, const PinholeCamera& camera,
                          const std::vector<float>* skinShare = nullptr);

  /// @brief fit() on the surface fused so far in @p tsdf: its voxels within
  /// surfaceBandVoxels voxels of the zero level set with weight at least surfaceMinWeight
  /// (CanonicalTsdf::surfacePoint, normal, skin), @p voxelBindings = bind() of the band's
  /// voxels, each point's skin share from its label votes. Nothing fused yet: no fit
  /// (zero stats).
  DeformationFitStats fitToSurface(const CanonicalTsdf& tsdf, const std::vector<NodeBinding>& voxelBindings,
                                   const std::vector<Eigen::Matrix<double, 3, 4>>& warps, const cv::Mat& depth,
                                   const cv::Mat& depthNormals, const PinholeCamera& camera);

  int nodeCount() const { return static_cast<int>(nodes_.size()); }
  const Eigen::Vector3f& node(int j) const { return nodes_[j]; }
  int nodeJoint(int j) const { return nodeJoints_[j]; }
  /// @brief The smoothness edges (j < k).
  const std::vector<std::pair<int, int>>& edges() const { return edges_; }
  const std::vector<Eigen::Vector3f>& translations() const { return translations_; }
  /// @brief std::invalid_argument unless one translation per node.
  void setTranslations(const std::vector<Eigen::Vector3f>& t);
  const EmbeddedDeformationParams& params() const { return params_; }

 private:
  /// @brief Whether a node of joint @p node may move a point of dominant joint @p point.
  static bool compatible(int node, int point);

  EmbeddedDeformationParams params_;
  std::vector<Eigen::Vector3f> nodes_;
  std::vector<int> nodeJoints_;
  std::vector<std::pair<int, int>> edges_;
  std::vector<int> adjStart_, adj_;  ///< per node its edge neighbours (CSR)
  std::vector<Eigen::Vector3f> translations_;
  // Node look-up grid (cell 2 s), CSR.
  Eigen::Vector3f gridLo_;
  std::array<int, 3> gridDims_{};
  std::vector<int> gridStart_, gridItems_;
};

/// @brief The dominant joint of @p skin (its largest weight).
int dominantJoint(const PointSkin& skin);

}  // namespace simulcap
