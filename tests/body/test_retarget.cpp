#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "Expect.h"
#include "TempDir.h"
#include "base/Error.h"
#include "body/Bvh.h"
#include "body/Kinematics.h"
#include "body/DefaultBody.h"
#include "body/Retarget.h"

namespace simulcap {
namespace {

const std::filesystem::path kCmu = SIMULCAP_CMU_DIR;

/// A ~1.72 m adult in SMPL's T-pose rest (after SMPL's mean-shape joint layout), floor at
/// y = 0: pelvis 0.96 m, ankles 8.5 cm and the balls of the feet 3 cm above the floor.
JointPositions adultRest() {
  const double v[kJointCount][3] = {
      {0.000, 0.960, 0.010},  {0.070, 0.870, 0.000},   {-0.070, 0.870, 0.000},
      {0.000, 1.070, -0.020}, {0.095, 0.500, 0.000},   {-0.095, 0.500, 0.000},
      {0.000, 1.200, -0.010}, {0.090, 0.085, -0.030},  {-0.090, 0.085, -0.030},
      {0.000, 1.255, 0.010},  {0.110, 0.030, 0.095},   {-0.110, 0.030, 0.095},
      {0.000, 1.470, -0.030}, {0.075, 1.380, -0.010},  {-0.075, 1.380, -0.010},
      {0.000, 1.570, 0.020},  {0.190, 1.410, -0.020},  {-0.190, 1.410, -0.020},
      {0.450, 1.395, -0.040}, {-0.450, 1.395, -0.040}, {0.715, 1.400, -0.035},
      {-0.715, 1.400, -0.035}, {0.800, 1.390, -0.045}, {-0.800, 1.390, -0.045}};
  JointPositions j;
  for (int k = 0; k < kJointCount; ++k) j[k] = Eigen::Vector3d(v[k][0], v[k][1], v[k][2]);
  return j;
}

bool allFinite(const PoseSequence& s) {
  for (const BodyPose& p : s.frames) {
    if (!p.translation.allFinite()) return false;
    for (const auto& r : p.rotations) {
      if (!r.allFinite()) return false;
    }
  }
  return true;
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

/// Largest angle between a retargeted limb bone and the BVH bone it follows.
double worstLimbBoneError(const BvhMotion& m, const PoseSequence& s, const JointPositions& rest,
                          const BvhNameMap& map, int firstBvhFrame) {
  double worst = 0.0;
  const int limbs[] = {kLeftKnee,  kRightKnee,  kLeftAnkle, kRightAnkle, kLeftShoulder,
                       kRightShoulder, kLeftElbow, kRightElbow, kLeftWrist, kRightWrist};
  for (size_t f = 0; f < s.frames.size(); f += 5) {
    const auto g = bvhGlobalTransforms(m, static_cast<int>(f) + firstBvhFrame);
    const JointPositions j = posedJoints(rest, s.frames[f]);
    for (int k : limbs) {
      const int p = kJointParents[k];
      const Eigen::Vector3d bvhBone = g[m.findJoint(map.bvhJoint[k])].translation() -
                                      g[m.findJoint(map.bvhJoint[p])].translation();
      worst = std::max(worst, angleDeg(j[k] - j[p], bvhBone));
    }
  }
  return worst;
}

TEST(Retarget, DetectsBothCmuConventions) {
  for (const char* clip : {"02_01.bvh", "01_14.bvh"}) {
    const BvhNameMap map = detectNameMap(readBvh(kCmu / clip));
    EXPECT_EQ(map.name, "cmu-motionbuilder") << clip;
    EXPECT_TRUE(map.cmu);
  }
  for (const char* clip : {"131_01.bvh", "131_03.bvh"}) {
    EXPECT_EQ(detectNameMap(readBvh(kCmu / clip)).name, "cmu-3dsmax") << clip;
  }
  // Every SMPL joint but the hands (fingers) is mapped.
  for (const BvhNameMap& map : {cmuMotionBuilderNameMap(), cmu3dsMaxNameMap()}) {
    for (int k = 0; k < kJointCount; ++k) {
      EXPECT_EQ(map.bvhJoint[k].empty(), k == kLeftHand || k == kRightHand) << kJointNames[k];
    }
  }
  // Other names: a clear error naming the file.
  BvhMotion other = readBvh(kCmu / "02_01.bvh");
  other.joints[other.findJoint("LeftUpLeg")].name = "Thigh_L";
  other.source = "renamed.bvh";
  test::expectInputError([&] { detectNameMap(other); }, "renamed.bvh", "LeftUpLeg");
}

TEST(Retarget, DetectsTheSyntheticFirstFrame) {
  EXPECT_TRUE(hasSyntheticFirstFrame(readBvh(kCmu / "02_01.bvh")));
  EXPECT_TRUE(hasSyntheticFirstFrame(readBvh(kCmu / "01_14.bvh")));
  EXPECT_FALSE(hasSyntheticFirstFrame(readBvh(kCmu / "131_01.bvh")));
  EXPECT_FALSE(hasSyntheticFirstFrame(readBvh(kCmu / "131_03.bvh")));
  // An all-zero rest frame in front of motion is synthetic too, even with a small jump.
  BvhMotion m = readBvh(kCmu / "131_01.bvh");
  for (const BvhJoint& j : m.joints) {
    for (size_t c = 0; c < j.channels.size(); ++c) {
      if (static_cast<int>(j.channels[c]) >= 3) m.frame(0)[j.firstChannel + static_cast<int>(c)] = 0.0;
    }
  }
  EXPECT_TRUE(hasSyntheticFirstFrame(m));

  const JointPositions rest = adultRest();
  RetargetInfo info;
  const PoseSequence walk = retargetBvh(readBvh(kCmu / "02_01.bvh"), rest, {}, &info);
  EXPECT_TRUE(info.skippedFirstFrame);
  EXPECT_EQ(walk.frames.size(), 343u);
  RetargetOptions keep;
  keep.firstFrame = FirstFrame::kKeep;
  EXPECT_EQ(retargetBvh(readBvh(kCmu / "02_01.bvh"), rest, keep).frames.size(), 344u);
  RetargetOptions skip;
  skip.firstFrame = FirstFrame::kSkip;
  EXPECT_EQ(retargetBvh(readBvh(kCmu / "131_01.bvh"), rest, skip).frames.size(), 993u);
  EXPECT_EQ(retargetBvh(readBvh(kCmu / "131_01.bvh"), rest).frames.size(), 994u);
}

TEST(Retarget, WalkingClipKeepsFeetOnTheFloorAndFacesForward) {
  const JointPositions rest = adultRest();
  const BvhMotion bvh = readBvh(kCmu / "02_01.bvh");
  RetargetOptions options;
  options.restFloorY = 0.0;
  RetargetInfo info;
  const PoseSequence walk = retargetBvh(bvh, rest, options, &info);
  ASSERT_EQ(walk.frames.size(), 343u);
  ASSERT_TRUE(allFinite(walk));
  EXPECT_DOUBLE_EQ(walk.fps, 120.0);
  EXPECT_NEAR(info.unitScale, kCmuUnitMetres, 1e-12);
  EXPECT_TRUE(info.bvhToBody.isIdentity());
  EXPECT_GT(info.legScale, 0.85);
  EXPECT_LT(info.legScale, 1.05);
  EXPECT_GT(info.floorContacts, 100);
  EXPECT_LT(info.floorTilt, 2.0);

  std::vector<JointPositions> joints;
  for (const BodyPose& p : walk.frames) joints.push_back(posedJoints(rest, p));
  const int n = static_cast<int>(joints.size());

  // Pelvis at a standing adult's height throughout.
  double pelvisLo = 1e9, pelvisHi = -1e9;
  for (const auto& j : joints) pelvisLo = std::min(pelvisLo, j[kPelvis].y()), pelvisHi = std::max(pelvisHi, j[kPelvis].y());
  EXPECT_GT(pelvisLo, 0.8);
  EXPECT_LT(pelvisHi, 1.1);

  // Stance frames (ball of the foot moving under 0.1 m/s horizontally): the lower of the
  // ankle and foot joints, minus its rest height, within a few centimetres of y = 0.
  int stance = 0;
  double worstStance = 0.0;
  for (auto [ankle, foot] : {std::pair{kLeftAnkle, kLeftFoot}, std::pair{kRightAnkle, kRightFoot}}) {
    for (int f = 1; f + 1 < n; ++f) {
      Eigen::Vector3d v = joints[f + 1][foot] - joints[f - 1][foot];
      v.y() = 0.0;
      if (v.norm() * walk.fps / 2.0 > 0.1) continue;
      ++stance;
      const double c = std::min(joints[f][ankle].y() - rest[ankle].y(), joints[f][foot].y() - rest[foot].y());
      worstStance = std::max(worstStance, std::fabs(c));
    }
  }
  EXPECT_GT(stance, 150);
  EXPECT_LT(worstStance, 0.03) << "stance frames " << stance;
  // No frame has a foot deep in the floor.
  for (const auto& j : joints) {
    for (int k : {kLeftAnkle, kRightAnkle, kLeftFoot, kRightFoot}) EXPECT_GT(j[k].y() - rest[k].y(), -0.03);
  }

  // Left is left: the left hip always and the left ankle (nearly always) on the body's +x.
  int leftAnkleLeft = 0;
  for (int f = 0; f < n; ++f) {
    const Eigen::Vector3d bodyLeft = axisAngleToMatrix(walk.frames[f].rotations[kPelvis]).col(0);
    EXPECT_GT((joints[f][kLeftHip] - joints[f][kRightHip]).dot(bodyLeft), 0.0) << f;
    if ((joints[f][kLeftAnkle] - joints[f][kRightAnkle]).dot(bodyLeft) > 0.0) ++leftAnkleLeft;
  }
  EXPECT_GT(leftAnkleLeft, 0.95 * n);

  // Faces the walking direction: the pelvis' forward axis along the displacement.
  Eigen::Vector3d travel = joints.back()[kPelvis] - joints.front()[kPelvis];
  travel.y() = 0.0;
  EXPECT_GT(travel.norm(), 2.5);  // ~3 m of walking (scaled to these legs)
  Eigen::Vector3d forward = Eigen::Vector3d::Zero();
  for (const BodyPose& p : walk.frames) forward += axisAngleToMatrix(p.rotations[kPelvis]).col(2);
  forward.y() = 0.0;
  EXPECT_GT(forward.normalized().dot(travel.normalized()), 0.95);
  // The head above the pelvis, the toes ahead of the ankles.
  for (const auto& j : joints) {
    EXPECT_GT(j[kHead].y() - j[kPelvis].y(), 0.45);
  }

  // The limbs point where the BVH's limbs point (without the floor levelling, a rotation
  // of the whole motion by info.floorTilt).
  EXPECT_LT(worstLimbBoneError(bvh, retargetBvh(bvh, rest), rest, cmuMotionBuilderNameMap(), 1), 0.01);
}

TEST(Retarget, WalkingClipOnTheDefaultBody) {
  // The embedded default body (soles on y = 0): the figures for the default shape.
  const JointPositions rest = defaultBodyGeneratorJoints();
  RetargetOptions options;
  options.restFloorY = 0.0;
  const PoseSequence walk = retargetBvh(readBvh(kCmu / "02_01.bvh"), rest, options);
  ASSERT_TRUE(allFinite(walk));
  std::vector<JointPositions> joints;
  for (const BodyPose& p : walk.frames) joints.push_back(posedJoints(rest, p));
  double pelvisLo = 1e9, pelvisHi = -1e9, worstStance = 0.0;
  int stance = 0;
  for (const auto& j : joints) {
    pelvisLo = std::min(pelvisLo, j[kPelvis].y());
    pelvisHi = std::max(pelvisHi, j[kPelvis].y());
  }
  for (auto [ankle, foot] : {std::pair{kLeftAnkle, kLeftFoot}, std::pair{kRightAnkle, kRightFoot}}) {
    for (std::size_t f = 1; f + 1 < joints.size(); ++f) {
      Eigen::Vector3d v = joints[f + 1][foot] - joints[f - 1][foot];
      v.y() = 0.0;
      if (v.norm() * walk.fps / 2.0 > 0.1) continue;  // swing
      ++stance;
      worstStance = std::max(worstStance, std::fabs(std::min(joints[f][ankle].y() - rest[ankle].y(),
                                                             joints[f][foot].y() - rest[foot].y())));
    }
  }
  EXPECT_GT(pelvisLo, 0.8);
  EXPECT_LT(pelvisHi, 1.1);
  EXPECT_GT(stance, 150);
  EXPECT_LT(worstStance, 0.03);
  RecordProperty("pelvis_min_m", std::to_string(pelvisLo));
  RecordProperty("pelvis_max_m", std::to_string(pelvisHi));
  RecordProperty("worst_stance_foot_m", std::to_string(worstStance));
  std::printf("default body, 02_01: pelvis %.3f..%.3f m, worst stance foot %.4f m over %d stance frames\n",
              pelvisLo, pelvisHi, worstStance, stance);
}

TEST(Retarget, ThreeDsMaxClipsWithArmsDownRestRetargetCleanly) {
  const JointPositions rest = adultRest();
  for (const char* clip : {"131_01.bvh", "131_03.bvh"}) {
    const BvhMotion bvh = readBvh(kCmu / clip);
    RetargetOptions options;
    options.restFloorY = 0.0;
    const PoseSequence s = retargetBvh(bvh, rest, options);
    EXPECT_EQ(static_cast<int>(s.frames.size()), bvh.frameCount) << clip;
    ASSERT_TRUE(allFinite(s)) << clip;
    // The rest has the arms hanging down (elbow below the shoulder): the alignment must
    // make the T-pose body's arms follow the BVH arms anyway.
    EXPECT_LT(worstLimbBoneError(bvh, retargetBvh(bvh, rest), rest, cmu3dsMaxNameMap(), 0), 0.01) << clip;
  }
}

TEST(Retarget, WholePlaygroundClipImports) {
  RetargetInfo info;
  const PoseSequence s = importBvh(kCmu / "01_14.bvh", adultRest(), {}, &info);
  EXPECT_EQ(s.frames.size(), 2338u);
  EXPECT_TRUE(allFinite(s));
  EXPECT_EQ(s.source, (kCmu / "01_14.bvh").string());
  EXPECT_EQ(info.sourceFrames, 2339);
}

TEST(Retarget, ResamplesToTheSequenceRate) {
  const JointPositions rest = adultRest();
  const PoseSequence full = importBvh(kCmu / "02_01.bvh", rest);
  RetargetOptions options;
  options.targetFps = 30.0;
  const PoseSequence quarter = importBvh(kCmu / "02_01.bvh", rest, options);
  EXPECT_DOUBLE_EQ(quarter.fps, 30.0);
  ASSERT_EQ(quarter.frames.size(), (full.frames.size() - 1) / 4 + 1);  // 86 of 343
  EXPECT_NEAR(static_cast<double>(quarter.frames.size()), full.frames.size() / 4.0, 1.0);
  for (size_t i = 0; i < quarter.frames.size(); ++i) {
    EXPECT_TRUE(quarter.frames[i].toVector().isApprox(full.frames[4 * i].toVector(), 1e-12)) << i;
  }

  // Between frames: slerp of the rotations, linear root.
  PoseSequence two;
  two.fps = 10.0;
  two.frames.resize(2);
  two.frames[1].rotations[kLeftElbow] = Eigen::Vector3d(0.0, 0.0, 1.2);
  two.frames[1].rotations[kPelvis] = Eigen::Vector3d(0.0, 2.8, 0.0);
  two.frames[1].translation = Eigen::Vector3d(1.0, 0.0, -2.0);
  const PoseSequence dense = resamplePoseSequence(two, 40.0);
  ASSERT_EQ(dense.frames.size(), 5u);
  EXPECT_TRUE(dense.frames[2].rotations[kLeftElbow].isApprox(Eigen::Vector3d(0, 0, 0.6), 1e-12));
  EXPECT_TRUE(dense.frames[1].rotations[kPelvis].isApprox(Eigen::Vector3d(0, 0.7, 0), 1e-12));
  EXPECT_TRUE(dense.frames[3].translation.isApprox(Eigen::Vector3d(0.75, 0, -1.5), 1e-12));
  EXPECT_TRUE(dense.frames[4].toVector().isApprox(two.frames[1].toVector(), 1e-12));
  EXPECT_THROW(resamplePoseSequence(two, 0.0), UsageError);
}

TEST(Retarget, UserNameMaps) {
  test::TempDir dir;
  const JointPositions rest = adultRest();
  const BvhMotion bvh = readBvh(kCmu / "02_01.bvh");

  // The MotionBuilder map written as JSON gives the same motion (but no CMU unit: it is
  // found from the skeleton's height, which picks the CMU unit for this skeleton).
  const BvhNameMap builtIn = cmuMotionBuilderNameMap();
  std::string json = "{ // SMPL joint -> BVH joint\n";
  for (int k = 0; k < kJointCount; ++k) {
    json += std::string(k ? ",\n" : "") + "  \"" + kJointNames[k] + "\": " +
            (builtIn.bvhJoint[k].empty() ? std::string("null") : "\"" + builtIn.bvhJoint[k] + "\"");
  }
  json += "\n}\n";
  test::writeBytes(dir / "map.json", json);
  RetargetOptions user;
  user.nameMap = readNameMap(dir / "map.json");
  RetargetInfo info;
  const PoseSequence a = retargetBvh(bvh, rest, user, &info);
  EXPECT_NEAR(info.unitScale, kCmuUnitMetres, 1e-12);
  const PoseSequence b = retargetBvh(bvh, rest);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (size_t f = 0; f < a.frames.size(); ++f) {
    ASSERT_TRUE(a.frames[f].toVector().isApprox(b.frames[f].toVector(), 1e-12)) << f;
  }

  // A map without spine2: spine1 -> spine3 is split evenly between spine2 and spine3.
  BvhNameMap noSpine2 = builtIn;
  noSpine2.name = "no-spine2";
  noSpine2.bvhJoint[kSpine2] = "";
  user.nameMap = noSpine2;
  const PoseSequence c = retargetBvh(bvh, rest, user);
  for (size_t f = 0; f < c.frames.size(); f += 10) {
    const BodyPose& p = c.frames[f];
    EXPECT_TRUE(p.rotations[kSpine2].isApprox(p.rotations[kSpine3], 1e-9)) << f;
    // spine3's global orientation is still the BVH's.
    const Eigen::Matrix3d g3 = axisAngleToMatrix(p.rotations[kPelvis]) * axisAngleToMatrix(p.rotations[kSpine1]) *
                               axisAngleToMatrix(p.rotations[kSpine2]) * axisAngleToMatrix(p.rotations[kSpine3]);
    const BodyPose& q = b.frames[f];
    const Eigen::Matrix3d h3 = axisAngleToMatrix(q.rotations[kPelvis]) * axisAngleToMatrix(q.rotations[kSpine1]) *
                               axisAngleToMatrix(q.rotations[kSpine2]) * axisAngleToMatrix(q.rotations[kSpine3]);
    EXPECT_TRUE(g3.isApprox(h3, 1e-9)) << f;
  }

  // Bad maps.
  test::writeBytes(dir / "bad.json", "{\"pelvis\": \"Hips\", \"tail\": \"Tail\"}");
  test::expectInputError([&] { readNameMap(dir / "bad.json"); }, dir / "bad.json", "unknown SMPL joint 'tail'");
  test::writeBytes(dir / "num.json", "{\"pelvis\": \"Hips\", \"head\": 3}");
  test::expectInputError([&] { readNameMap(dir / "num.json"); }, dir / "num.json", "'head'");
  test::writeBytes(dir / "nopelvis.json", "{\"head\": \"Head\"}");
  test::expectInputError([&] { readNameMap(dir / "nopelvis.json"); }, dir / "nopelvis.json", "pelvis");
  test::writeBytes(dir / "missing.json", "{\"pelvis\": \"Hips\", \"head\": \"Skull\"}");
  user.nameMap = readNameMap(dir / "missing.json");
  test::expectInputError([&] { retargetBvh(bvh, rest, user); }, kCmu / "02_01.bvh", "'Skull'");
}

TEST(Retarget, UnitsAndAxesAreFoundFromTheSkeleton) {
  const JointPositions rest = adultRest();
  BvhMotion bvh = readBvh(kCmu / "131_01.bvh");
  BvhNameMap map = cmu3dsMaxNameMap();
  map.cmu = false;  // as if a user map: the unit comes from the skeleton's height
  RetargetOptions options;
  options.nameMap = map;
  RetargetInfo info;
  const PoseSequence ref = retargetBvh(bvh, rest, options, &info);
  EXPECT_NEAR(info.unitScale, kCmuUnitMetres, 1e-12);

  // The same clip in centimetres with Z up (x -> x, y -> z, z -> -y): same poses, and
  // the same root trajectory once the leg scale absorbs the unit.
  Eigen::Matrix3d M;
  M << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const double cm = kCmuUnitMetres / 0.01;
  BvhMotion zUp = bvh;
  for (BvhJoint& j : zUp.joints) j.offset = cm * (M * j.offset);
  // Root: rotation channels Z Y X of R become those of M R M^T, positions M p.
  const BvhJoint& root = bvh.joints[0];
  for (int f = 0; f < bvh.frameCount; ++f) {
    double* v = zUp.frame(f);
    const Eigen::Vector3d p = cm * (M * Eigen::Vector3d(v[0], v[1], v[2]));
    const Eigen::Matrix3d r = M * bvhLocalRotation(root, bvh.frame(f)) * M.transpose();
    // Z Y X Euler angles of r (r = Rz(a) Ry(b) Rx(c)).
    const Eigen::Vector3d zyx = r.eulerAngles(2, 1, 0) * (180.0 / M_PI);
    v[0] = p.x(), v[1] = p.y(), v[2] = p.z();
    v[3] = zyx[0], v[4] = zyx[1], v[5] = zyx[2];
  }
  // Non-root joints: their rotations must be conjugated too; keep the test to the
  // rotation-free rest by zeroing them in both clips.
  for (BvhMotion* m : {&bvh, &zUp}) {
    for (size_t j = 1; j < m->joints.size(); ++j) {
      for (size_t c = 0; c < m->joints[j].channels.size(); ++c) {
        for (int f = 0; f < m->frameCount; ++f) m->frame(f)[m->joints[j].firstChannel + static_cast<int>(c)] = 0.0;
      }
    }
  }
  options.firstFrame = FirstFrame::kKeep;
  const PoseSequence a = retargetBvh(bvh, rest, options);
  RetargetInfo zInfo;
  const PoseSequence b = retargetBvh(zUp, rest, options, &zInfo);
  EXPECT_NEAR(zInfo.unitScale, 0.01, 1e-12);
  EXPECT_TRUE(zInfo.bvhToBody.isApprox(M.transpose()));
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (size_t f = 0; f < a.frames.size(); f += 25) {
    EXPECT_TRUE(a.frames[f].toVector().isApprox(b.frames[f].toVector(), 1e-6)) << f;
  }
}

}  // namespace
}  // namespace simulcap
