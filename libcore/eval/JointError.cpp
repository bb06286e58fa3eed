#include "eval/JointError.h"

#include <Eigen/Dense>
#include <stdexcept>
#include <string>

namespace simulcap {
namespace {

void requireJointPair(const JointSet& a, const JointSet& b, const char* function) {
  if (a.rows() == 0 || b.rows() == 0) {
    throw std::invalid_argument(std::string(function) + ": empty joint set");
  }
  if (a.rows() != b.rows()) {
    throw std::invalid_argument(std::string(function) + ": " + std::to_string(a.rows()) +
                                " predicted joints but " + std::to_string(b.rows()) +
                                " ground-truth joints");
  }
  if (!a.allFinite() || !b.allFinite()) {
    throw std::invalid_argument(std::string(function) + ": non-finite joint position");
  }
}

}  // namespace

JointSet Similarity::apply(const JointSet& x) const {
  return ((scale * x * rotation.transpose()).rowwise() + translation.transpose()).eval();
}

Eigen::VectorXd jointErrors(const JointSet& predicted, const JointSet& truth) {
  requireJointPair(predicted, truth, "jointErrors");
  return (predicted - truth).rowwise().norm();
}

double mpjpe(const JointSet& predicted, const JointSet& truth) {
  return jointErrors(predicted, truth).mean();
}

Similarity procrustesAlign(const JointSet& source, const JointSet& target) {
  requireJointPair(source, target, "procrustesAlign");
  const JointSet X = source.rowwise() - source.colwise().mean();
  if (!(X.squaredNorm() > 0)) {
    throw std::invalid_argument("procrustesAlign: the source joints all coincide");
  }
  // Umeyama 1991 (rotation with det +1, translation, scale), as Eigen implements it.
  const Eigen::Matrix4d T = Eigen::umeyama(source.transpose(), target.transpose(), true);
  Similarity out;
  out.scale = T.topLeftCorner<3, 3>().col(0).norm();
  out.rotation = T.topLeftCorner<3, 3>() / out.scale;
  out.translation = T.topRightCorner<3, 1>();
  return out;
}

double paMpjpe(const JointSet& predicted, const JointSet& truth, Similarity* alignment) {
  const Similarity sim = procrustesAlign(predicted, truth);
  if (alignment) *alignment = sim;
  return mpjpe(sim.apply(predicted), truth);
}

JointErrorSeries sequenceJointErrors(const std::vector<JointSet>& predicted,
                                     const std::vector<JointSet>& truth) {
  if (predicted.empty() || predicted.size() != truth.size()) {
    throw std::invalid_argument("sequenceJointErrors: " + std::to_string(predicted.size()) +
                                " predicted frames and " + std::to_string(truth.size()) +
                                " ground-truth frames (need the same, non-zero)");
  }
  JointErrorSeries s;
  for (std::size_t f = 0; f < predicted.size(); ++f) {
    try {
      s.mpjpe.push_back(mpjpe(predicted[f], truth[f]));
      s.pa_mpjpe.push_back(paMpjpe(predicted[f], truth[f]));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("sequenceJointErrors: frame " + std::to_string(f) + ": " +
                                  e.what());
    }
    s.mean_mpjpe += s.mpjpe.back();
    s.mean_pa_mpjpe += s.pa_mpjpe.back();
  }
  s.mean_mpjpe /= double(predicted.size());
  s.mean_pa_mpjpe /= double(predicted.size());
  return s;
}

}  // namespace simulcap
