#pragma once
/// @file PosePriorCost.h
/// @brief The pose prior as a Ceres cost (include only where Ceres is used: the tracker).
///
/// PosePriorCost: one parameter block of PosePrior::dimension() doubles (the stacked
/// axis-angles of PosePrior::joints()); dimension() + 1 residuals, see PosePrior::residual().
///
/// PosePriorIncrementCost: the same residuals on one 3-D block per prior joint, holding that
/// joint's world-axis increment delta_k at a PoseLinearization (PoseIncrement.h), so it sits
/// beside a data term on per-joint blocks (Ceres forbids overlapping blocks of different
/// sizes, which the 63-D block would be). Chain rule per block:
///   d r / d delta_k = (d r / d theta_k) J_l(theta_k)^-1 J_l(u_k) Q_parent(k)^T.

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <stdexcept>
#include <vector>
#include <string>

#include "body/PoseIncrement.h"
#include "body/PosePrior.h"

namespace simulcap {

/// @brief @p k if it is -1 or a component of @p prior, else std::invalid_argument.
inline int checkedPriorComponent(const PosePrior& prior, int k) {
  if (k < -1 || k >= prior.componentCount()) {
    throw std::invalid_argument("pose prior: fixComponent(" + std::to_string(k) + ") of " +
                                std::to_string(prior.componentCount()) + " components");
  }
  return k;
}

class PosePriorCost : public ceres::CostFunction {
 public:
  /// @brief @p prior must outlive the cost. @p weight scales the residuals (sqrt of the
  /// energy weight, e.g. sqrt(l_pri) of Eq. 1).
  explicit PosePriorCost(const PosePrior& prior, double weight = 1.0)
      : prior_(prior), weight_(weight) {
    set_num_residuals(prior.dimension() + 1);
    mutable_parameter_block_sizes()->push_back(prior.dimension());
  }

  /// @brief Evaluates with mixture component @p k from now on (e.g. k* at the start of
  /// each outer iteration, PosePrior::energy), or with the minimising component (-1, the
  /// default). std::invalid_argument for another value.
  void fixComponent(int k) { component_ = checkedPriorComponent(prior_, k); }
  /// @brief The fixed component, -1 when it follows the minimum.
  int fixedComponent() const { return component_; }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    double* jacobian = jacobians ? jacobians[0] : nullptr;
    prior_.residual(parameters[0], residuals, jacobian, component_);
    const int rows = prior_.dimension() + 1;
    for (int i = 0; i < rows; ++i) residuals[i] *= weight_;
    if (jacobian) {
      for (int i = 0; i < rows * prior_.dimension(); ++i) jacobian[i] *= weight_;
    }
    return true;
  }

 private:
  const PosePrior& prior_;
  double weight_;
  int component_ = -1;
};

class PosePriorIncrementCost : public ceres::CostFunction {
 public:
  /// @brief @p prior and @p linearization must outlive the cost; the caller moves the
  /// linearisation (and resets its delta blocks to 0) between outer iterations. Parameter
  /// block j is the increment of joint prior.joints()[j].
  PosePriorIncrementCost(const PosePrior& prior, const PoseLinearization& linearization,
                         double weight = 1.0)
      : prior_(prior), lin_(linearization), weight_(weight) {
    set_num_residuals(prior.dimension() + 1);
    for (std::size_t j = 0; j < prior.joints().size(); ++j) mutable_parameter_block_sizes()->push_back(3);
  }

  /// @brief As PosePriorCost::fixComponent.
  void fixComponent(int k) { component_ = checkedPriorComponent(prior_, k); }
  int fixedComponent() const { return component_; }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const std::vector<int>& joints = prior_.joints();
    const int d = prior_.dimension(), rows = d + 1, n = static_cast<int>(joints.size());
    Eigen::VectorXd theta(d);
    std::vector<Eigen::Matrix3d> chain(jacobians ? n : 0);
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector3d delta(parameters[j][0], parameters[j][1], parameters[j][2]);
      theta.segment<3>(3 * j) = lin_.jointRotation(joints[j], delta, jacobians ? &chain[j] : nullptr);
    }
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> full;
    if (jacobians) full.resize(rows, d);
    prior_.residual(theta.data(), residuals, jacobians ? full.data() : nullptr, component_);
    for (int i = 0; i < rows; ++i) residuals[i] *= weight_;
    if (!jacobians) return true;
    for (int j = 0; j < n; ++j) {
      if (!jacobians[j]) continue;
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> block(jacobians[j], rows, 3);
      block = weight_ * full.middleCols<3>(3 * j) * chain[j];
    }
    return true;
  }

 private:
  const PosePrior& prior_;
  const PoseLinearization& lin_;
  double weight_;
  int component_ = -1;
};

}  // namespace simulcap
