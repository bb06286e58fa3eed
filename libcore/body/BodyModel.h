#pragma once
/// @file BodyModel.h
/// @brief An SMPL-like linear body model (data only; skinning lives in Skinning.h):
///
///   v_rest(beta) = T + S beta                        (template + shape blend shapes)
///   J(beta)      = R v_rest(beta)                    (joints: weighted vertex averages)
///   v_posed      = sum_k w_k G_k(theta, J) G_k(0, J)^-1 v_rest    (linear blend skinning)
///
/// No pose-dependent blend shapes (SMPL's P) in this model: the default body has none and a
/// converted SMPL model drops them (documented in the converter).

#include <Eigen/Core>
#include <array>
#include <string>
#include <utility>
#include <vector>

#include "body/Skeleton.h"
#include "mesh/TriMesh.h"

namespace simulcap {

inline constexpr int kMaxInfluences = 4;

struct BodyModel {
  std::string name;                     ///< e.g. "simulcap-default"
  std::vector<Vec3f> templateVertices;  ///< T, in the T-pose rest, body frame, metres
  std::vector<Vec3i> faces;             ///< counter-clockwise seen from outside
  /// Shape blend shapes: column c holds the 3n displacements (x0 y0 z0 x1 ...) per unit
  /// of coefficient c.
  Eigen::MatrixXf shapeDirs;
  std::vector<std::string> shapeNames;  ///< physical meaning of each coefficient
  /// Joint regressor: for each joint, (vertex, weight) pairs; weights sum to 1.
  std::array<std::vector<std::pair<int, float>>, kJointCount> jointRegressor;
  /// LBS: up to 4 influences per vertex; unused slots have weight 0 (joint 0); weights
  /// of a vertex sum to 1.
  std::vector<std::array<int, kMaxInfluences>> skinJoints;
  std::vector<std::array<float, kMaxInfluences>> skinWeights;
  std::vector<BodyPart> partLabels;     ///< per vertex

  int vertexCount() const { return static_cast<int>(templateVertices.size()); }
  int shapeCount() const { return static_cast<int>(shapeDirs.cols()); }
};

}  // namespace simulcap
