#pragma once
/// @file PosePrior.h
/// @brief Gaussian-mixture pose prior over joint rotations, evaluated as SMPLify's
/// max-mixture negative log-likelihood (Bogo et al. 2016):
///
///   E(theta) = min_k [ 1/2 (theta - mu_k)^T Sigma_k^-1 (theta - mu_k) - log(c_k) ],
///   c_k = w_k / sqrt(det(Sigma_k))                 (the normalisation of component k),
///
/// theta = the axis-angle rotations of the prior's joints (the non-root joints that motion
/// capture observes: by default all but the pelvis and the two hands), stacked. As a
/// least-squares residual for Ceres with k* the minimising component:
///
///   r(theta) = [ L_k*^T (theta - mu_k*) / sqrt(2) ; sqrt(-log(c_k*) - m) ],
///   J        = [ L_k*^T / sqrt(2) ; 0 ],
///
/// where Sigma_k^-1 = L_k L_k^T and m = min_k(-log c_k) keeps the constant term real, so
/// that |r|^2 = E(theta) - m. (The switch of k* makes r discontinuous, as in SMPLify.)
///
/// Fitting: EM from a deterministic k-means++ start; each covariance is shrunk towards its
/// diagonal and floored, Sigma = (1 - a) S + a diag(S) + eps I, because a full 63-D
/// covariance per component is poorly determined by a few thousand frames.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "body/Skeleton.h"

namespace simulcap {

struct PosePriorFitOptions {
  int components = 8;          ///< as SMPLify
  int iterations = 100;        ///< EM iterations (stops earlier on convergence)
  double shrinkage = 0.3;      ///< a: weight of the diagonal in the covariance estimate
  double varianceFloor = 1e-4; ///< eps, rad^2
  unsigned seed = 1;           ///< k-means++ initialisation
};

class PosePrior {
 public:
  /// @brief Default prior joints: every joint but the pelvis and the hands (CMU does not
  /// capture the hands).
  static std::vector<int> defaultJoints();

  /// @brief Fits the mixture to @p samples (one column per frame, 3 * joints.size() rows).
  static PosePrior fit(const Eigen::MatrixXd& samples, const std::vector<int>& joints,
                       const PosePriorFitOptions& options = {});

  /// @brief The prior's part of a pose (3 * jointCount() numbers).
  Eigen::VectorXd select(const BodyPose& pose) const;

  /// @brief E(theta) above; @p component receives k* when not null.
  double energy(const Eigen::VectorXd& theta, int* component = nullptr) const;
  /// @brief Residual r (dimension + 1 entries) and optionally its Jacobian (row-major
  /// (dimension + 1) x dimension, may be null), as Ceres wants them, for component
  /// @p component, or for the minimising k* when it is -1. A solver fixes the component
  /// per outer iteration (at k* of the iteration's start): the max-mixture's switch of k*
  /// inside an iteration makes r jump.
  void residual(const double* theta, double* r, double* jacobian, int component = -1) const;

  int dimension() const { return static_cast<int>(3 * joints_.size()); }
  int componentCount() const { return static_cast<int>(weights_.size()); }
  const std::vector<int>& joints() const { return joints_; }
  const std::vector<double>& weights() const { return weights_; }
  const Eigen::VectorXd& mean(int k) const { return means_[k]; }

  /// @brief JSON file (documented in libcore/body/README.md); read validates it and throws
  /// InputError naming the file.
  void write(const std::filesystem::path& file) const;
  static PosePrior read(const std::filesystem::path& file);

 private:
  void finalize();  ///< precisions, Cholesky factors and constants from covariances

  std::vector<int> joints_;
  std::vector<double> weights_;
  std::vector<Eigen::VectorXd> means_;
  std::vector<Eigen::MatrixXd> covariances_;
  std::vector<Eigen::MatrixXd> choleskyT_;  ///< L_k^T with Sigma_k^-1 = L_k L_k^T
  std::vector<double> negLogC_;             ///< -log(c_k)
  double minNegLogC_ = 0;
};

/// @brief The shipped prior (datasets/body/pose_prior.json), found beside the project's
/// config folder (Config::defaultDirectory()/..: the source tree, or share/simulcap).
std::filesystem::path defaultPosePriorFile();

/// @brief The prior joints' rotations of every @p stride-th frame of each clip, one column
/// per frame (the input of PosePrior::fit).
Eigen::MatrixXd posePriorSamples(const std::vector<PoseSequence>& clips,
                                 const std::vector<int>& joints, int stride);

/// @brief Random rotations for comparison: per joint an axis uniform on the sphere and an
/// angle uniform in [0, pi]; @p count columns, deterministic in @p seed.
Eigen::MatrixXd randomRotationSamples(int jointCount, int count, unsigned seed);

/// @brief One fold of leave-one-clip-out validation: the prior fitted without clip
/// @p heldOut scores that clip's frames and random rotations.
struct PosePriorFold {
  std::string heldOut;
  int frames = 0;
  double medianHeldOut = 0;    ///< median energy of the held-out clip's frames
  double medianRandom = 0;     ///< median energy of random rotations
  double worseThanRandom = 0;  ///< fraction of held-out frames scoring above the random median
};

/// @brief Fits a prior on all clips but one, for each clip in turn.
std::vector<PosePriorFold> leaveOneClipOut(const std::vector<PoseSequence>& clips,
                                           const std::vector<int>& joints, int stride,
                                           const PosePriorFitOptions& options = {});

}  // namespace simulcap
