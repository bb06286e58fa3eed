#include <cmath>
#include <cstdio>
#include <string>

#include "body/BodyModel.h"
#include "body/BodyModelIO.h"

namespace simulcap {

namespace {

std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", x);
  return buf;
}

std::string count(std::size_t n) { return std::to_string(n); }

}  // namespace

std::string validateBodyModel(const BodyModel& model) {
  const std::size_t n = model.templateVertices.size();
  const int nInt = static_cast<int>(n);
  if (n == 0) return "no template vertices";
  for (std::size_t i = 0; i < n; ++i) {
    if (!model.templateVertices[i].allFinite()) {
      return "vertex " + count(i) + ": template position is not finite";
    }
  }

  for (std::size_t f = 0; f < model.faces.size(); ++f) {
    const Vec3i& face = model.faces[f];
    for (int c = 0; c < 3; ++c) {
      if (face[c] < 0 || face[c] >= nInt) {
        return "face " + count(f) + " refers to vertex " + std::to_string(face[c]) + " of " +
               count(n);
      }
    }
    if (face[0] == face[1] || face[1] == face[2] || face[0] == face[2]) {
      return "face " + count(f) + " repeats a vertex";
    }
  }

  const Eigen::MatrixXf& dirs = model.shapeDirs;
  if (dirs.cols() > 0 && dirs.rows() != static_cast<Eigen::Index>(3 * n)) {
    return "shape directions have " + std::to_string(dirs.rows()) + " rows, expected 3 x " +
           count(n) + " = " + count(3 * n);
  }
  if (model.shapeNames.size() != static_cast<std::size_t>(dirs.cols())) {
    return count(model.shapeNames.size()) + " shape names for " + std::to_string(dirs.cols()) +
           " shape directions";
  }
  for (Eigen::Index c = 0; c < dirs.cols(); ++c) {
    for (Eigen::Index r = 0; r < dirs.rows(); ++r) {
      if (!std::isfinite(dirs(r, c))) {
        return "shape direction " + std::to_string(c) + " (" + model.shapeNames[c] + "): vertex " +
               std::to_string(r / 3) + " is not finite";
      }
    }
  }

  for (int j = 0; j < kJointCount; ++j) {
    const auto& row = model.jointRegressor[j];
    const std::string where = std::string("joint regressor row ") + kJointNames[j];
    if (row.empty()) return where + " is empty";
    double sum = 0.0;
    for (const auto& [v, w] : row) {
      if (v < 0 || v >= nInt) {
        return where + " refers to vertex " + std::to_string(v) + " of " + count(n);
      }
      if (!std::isfinite(w))
        return where + ": weight of vertex " + std::to_string(v) + " is not finite";
      sum += w;
    }
    if (std::abs(sum - 1.0) > kBodyWeightSumTolerance) {
      return where + ": weights sum to " + number(sum);
    }
  }

  if (model.skinJoints.size() != n || model.skinWeights.size() != n) {
    return "skin joints/weights for " + count(model.skinJoints.size()) + "/" +
           count(model.skinWeights.size()) + " vertices, expected " + count(n);
  }
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0.0;
    for (int s = 0; s < kMaxInfluences; ++s) {
      const int joint = model.skinJoints[i][s];
      const float w = model.skinWeights[i][s];
      if (joint < 0 || joint >= kJointCount) {
        return "vertex " + count(i) + ": skin joint " + std::to_string(joint) + " of " +
               std::to_string(kJointCount);
      }
      if (!std::isfinite(w)) return "vertex " + count(i) + ": skin weight is not finite";
      if (w < 0.0f) return "vertex " + count(i) + ": negative skin weight " + number(w);
      sum += w;
    }
    if (std::abs(sum - 1.0) > kBodyWeightSumTolerance) {
      return "vertex " + count(i) + ": skin weights sum to " + number(sum);
    }
  }

  if (model.partLabels.size() != n) {
    return count(model.partLabels.size()) + " part labels for " + count(n) + " vertices";
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (static_cast<int>(model.partLabels[i]) >= static_cast<int>(BodyPart::kCount)) {
      return "vertex " + count(i) + ": part label " +
             std::to_string(static_cast<int>(model.partLabels[i])) + " of " +
             std::to_string(static_cast<int>(BodyPart::kCount));
    }
  }
  return {};
}

}  // namespace simulcap
