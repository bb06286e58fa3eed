#pragma once
/// @brief MPJPE (metres) between two poses of one skeleton, through libcore/eval's mpjpe.

#include "body/Kinematics.h"
#include "eval/JointError.h"

namespace simulcap::test {

inline double poseMpjpe(const JointPositions& rest, const BodyPose& a, const BodyPose& b) {
  return mpjpe(toJointSet(posedJoints(rest, a)), toJointSet(posedJoints(rest, b)));
}

}  // namespace simulcap::test
