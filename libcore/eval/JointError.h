#pragma once
/// @file JointError.h
/// @brief Joint position errors: MPJPE and PA-MPJPE (after similarity Procrustes alignment).
///
/// For predicted joints x_k and ground truth y_k, k = 1..N (rows of N x 3 matrices):
///   MPJPE    = (1/N) sum_k |x_k - y_k|
///   PA-MPJPE = (1/N) sum_k |s R x_k + t - y_k|,  (s, R, t) = argmin sum_k |s R x_k + t - y_k|^2
/// over scale s >= 0, rotation R (det R = +1, no reflection) and translation t, in closed
/// form (Umeyama 1991): with means mx, my, centred X_k = x_k - mx, Y_k = y_k - my,
///   var_x = (1/N) sum |X_k|^2,  Sigma = (1/N) sum Y_k X_k^T = U D V^T (SVD),
///   S = diag(1, 1, det(U) det(V) < 0 ? -1 : 1),  R = U S V^T,
///   s = trace(D S) / var_x,  t = my - s R mx   (computed by Eigen::umeyama).
/// Units are the input's (metres here; reports print millimetres). A sequence's figure is
/// the mean over frames of the per-frame values (frames weigh equally).

#include <Eigen/Core>
#include <vector>

namespace simulcap {

/// N joints, one per row (x, y, z).
using JointSet = Eigen::Matrix<double, Eigen::Dynamic, 3>;

/// @brief A JointSet from any container of 3-vectors (e.g. body's JointPositions).
template <class Container>
JointSet toJointSet(const Container& joints) {
  JointSet out(static_cast<Eigen::Index>(joints.size()), 3);
  Eigen::Index k = 0;
  for (const auto& j : joints) out.row(k++) = j.template cast<double>().transpose();
  return out;
}

/// y = scale * rotation * x + translation.
struct Similarity {
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  /// @brief Apply to every row of @p x.
  JointSet apply(const JointSet& x) const;
};

/// @brief Per-joint Euclidean errors |x_k - y_k|. Throws std::invalid_argument when the
/// sets are empty, differ in size or hold non-finite values.
Eigen::VectorXd jointErrors(const JointSet& predicted, const JointSet& truth);

/// @brief MPJPE (see the file comment).
double mpjpe(const JointSet& predicted, const JointSet& truth);

/// @brief Umeyama's similarity taking @p source onto @p target. Throws additionally when
/// the source joints all coincide (var_x = 0).
Similarity procrustesAlign(const JointSet& source, const JointSet& target);

/// @brief PA-MPJPE: MPJPE of procrustesAlign(predicted, truth).apply(predicted) against
/// @p truth; the alignment is returned through @p alignment when not null.
double paMpjpe(const JointSet& predicted, const JointSet& truth, Similarity* alignment = nullptr);

/// Per-frame errors of a sequence and their means.
struct JointErrorSeries {
  std::vector<double> mpjpe;     ///< per frame
  std::vector<double> pa_mpjpe;  ///< per frame
  double mean_mpjpe = 0;         ///< mean over frames
  double mean_pa_mpjpe = 0;      ///< mean over frames
};

/// @brief Per-frame MPJPE and PA-MPJPE; throws when the frame counts differ or are zero
/// (the message names the frame of any per-frame problem).
JointErrorSeries sequenceJointErrors(const std::vector<JointSet>& predicted,
                                     const std::vector<JointSet>& truth);

}  // namespace simulcap
