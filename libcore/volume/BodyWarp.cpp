#include "volume/BodyWarp.h"

#include <Eigen/LU>

namespace simulcap {

std::vector<PointSkin> pointSkinsOf(const BodyModel& model) {
  std::vector<PointSkin> skins(static_cast<std::size_t>(model.vertexCount()));
  for (int i = 0; i < model.vertexCount(); ++i) {
    for (int k = 0; k < kMaxInfluences && k < 4; ++k) {
      skins[i].joints[k] = static_cast<std::uint8_t>(model.skinJoints[i][k]);
      skins[i].weights[k] = model.skinWeights[i][k];
    }
  }
  return skins;
}

namespace {

/// @brief The 24 skinning transforms A_k of @p pose as 4 x 4 matrices.
std::vector<Eigen::Matrix4d> skinTransforms(const SkinningModel& model, const Eigen::VectorXd& shape,
                                            const BodyPose& pose) {
  SkinningWorkspace ws(model);
  skinBody(model, pose, shape, ws, kSkinVertices);
  std::vector<Eigen::Matrix4d> A(kJointCount, Eigen::Matrix4d::Identity());
  for (int k = 0; k < kJointCount; ++k) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) A[k](r, c) = ws.skinTransforms[12 * k + 4 * r + c];
  }
  return A;
}

}  // namespace

std::vector<Eigen::Matrix<double, 3, 4>> relativeJointTransforms(const SkinningModel& model,
                                                                 const Eigen::VectorXd& shape,
                                                                 const BodyPose& from, const BodyPose& to,
                                                                 const Eigen::Matrix4d& worldToFrame) {
  const std::vector<Eigen::Matrix4d> a = skinTransforms(model, shape, from), b = skinTransforms(model, shape, to);
  const Eigen::Matrix4d inv = worldToFrame.inverse();
  std::vector<Eigen::Matrix<double, 3, 4>> out(kJointCount);
  for (int k = 0; k < kJointCount; ++k) out[k] = (worldToFrame * b[k] * a[k].inverse() * inv).topRows<3>();
  return out;
}

}  // namespace simulcap
