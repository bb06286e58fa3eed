#include "body/Skeleton.h"

namespace simulcap {

const std::array<const char*, kJointCount> kJointNames = {
    "pelvis",         "left_hip",       "right_hip",      "spine1",       "left_knee",
    "right_knee",     "spine2",         "left_ankle",     "right_ankle",  "spine3",
    "left_foot",      "right_foot",     "neck",           "left_collar",  "right_collar",
    "head",           "left_shoulder",  "right_shoulder", "left_elbow",   "right_elbow",
    "left_wrist",     "right_wrist",    "left_hand",      "right_hand"};

const std::array<int, kJointCount> kJointParents = {-1, 0,  0,  0,  1,  2,  3,  4,
                                                    5,  6,  7,  8,  9,  9,  9,  12,
                                                    13, 14, 16, 17, 18, 19, 20, 21};

const std::array<const char*, static_cast<int>(BodyPart::kCount)> kBodyPartNames = {
    "head",        "neck",         "torso",      "left_upper_arm", "right_upper_arm",
    "left_forearm", "right_forearm", "left_hand", "right_hand",     "pelvis",
    "left_thigh",  "right_thigh",  "left_shin",  "right_shin",     "left_foot",
    "right_foot"};

int jointIndex(const std::string& name) {
  for (int j = 0; j < kJointCount; ++j) {
    if (name == kJointNames[j]) return j;
  }
  return -1;
}

Eigen::Matrix<double, 75, 1> BodyPose::toVector() const {
  Eigen::Matrix<double, 75, 1> v;
  for (int j = 0; j < kJointCount; ++j) v.segment<3>(3 * j) = rotations[j];
  v.tail<3>() = translation;
  return v;
}

BodyPose BodyPose::fromVector(const Eigen::Matrix<double, 75, 1>& v) {
  BodyPose p;
  for (int j = 0; j < kJointCount; ++j) p.rotations[j] = v.segment<3>(3 * j);
  p.translation = v.tail<3>();
  return p;
}

}  // namespace simulcap
