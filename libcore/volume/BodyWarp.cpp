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

std::vector<Eigen::Matrix<double, 3, 4>> relativeJointTransforms(const JointPositions& restJoints,
                                                                 const BodyPose& from, const BodyPose& to,
                                                                 const Eigen::Matrix4d& worldToFrame) {
  const JointTransforms a = forwardKinematics(restJoints, from), b = forwardKinematics(restJoints, to);
  const Eigen::Matrix4d inv = worldToFrame.inverse();
  std::vector<Eigen::Matrix<double, 3, 4>> out(kJointCount);
  for (int k = 0; k < kJointCount; ++k) {
    out[k] = (worldToFrame * (b[k] * a[k].inverse()).matrix() * inv).topRows<3>();
  }
  return out;
}

}  // namespace simulcap
