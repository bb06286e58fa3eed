#pragma once
/// @file PosePriorCost.h
/// @brief The pose prior as a Ceres cost (include only where Ceres is used: the tracker).
/// One parameter block of PosePrior::dimension() doubles (the stacked axis-angles of
/// PosePrior::joints()); dimension() + 1 residuals, see PosePrior::residual().

#include <ceres/cost_function.h>

#include <stdexcept>
#include <string>

#include "body/PosePrior.h"

namespace simulcap {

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
  void fixComponent(int k) {
    if (k < -1 || k >= prior_.componentCount()) {
      throw std::invalid_argument("PosePriorCost::fixComponent: component " +
                                  std::to_string(k) + " of " +
                                  std::to_string(prior_.componentCount()));
    }
    component_ = k;
  }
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

}  // namespace simulcap
