/// The floor, the world frame and the person mask on the shared tiny sequence, against its
/// ground truth: the floor y = 0 of gt/body/info.json's world_to_main (the generator's
/// world is the floor frame) and the labels gt/labels > 0.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <cstdio>

#include "SynthFixture.h"
#include "base/Json.h"
#include "io/RgbdSequence.h"
#include "scene/FloorDetection.h"
#include "scene/PersonMask.h"

namespace simulcap {
namespace {

class SceneOnTiny : public test::SynthSequenceTest<test::kSynthTiny> {};

Eigen::Matrix4d trueWorldToMain(const std::filesystem::path& seq) {
  const OrderedJson info = readJsonFile(seq / "gt/body/info.json");
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = info.at("world_to_main").at(4 * r + c).get<double>();
  return T;
}

double iou(const cv::Mat& a, const cv::Mat& b) {
  const int inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni == 0 ? 1.0 : double(inter) / uni;
}

TEST_F(SceneOnTiny, FloorMatchesTheTruthInEveryFrameTried) {
  const RgbdSequence seq = RgbdSequence::open(dir());
  const FloorPlane truth = floorOfWorldToMain(trueWorldToMain(dir()));
  for (int f : {0, 11, 22, 40, 66}) {  // 0: the first turn-around frame, the one used
    const FloorFit fit = detectFloor(seq.readDepthMetres(f), seq.camera().intrinsics, FloorParams{});
    const FloorDifference d = compareFloors(fit.plane, truth);
    std::printf("frame %d: %.4f degrees, %.2f mm, %d inliers, rms %.2f mm\n", f, d.angleDeg,
                d.offsetM * 1e3, fit.inliers, fit.rmsM * 1e3);
    EXPECT_LT(d.angleDeg, 0.5) << "frame " << f;
    EXPECT_LT(d.offsetM, 0.005) << "frame " << f;
    EXPECT_GT(-fit.plane.normal.y(), 0.9) << "the wall faces the camera; the floor faces up";
  }
}

TEST_F(SceneOnTiny, WorldFrameFromTheFloorAndThePersonAgreesWithTheGenerators) {
  const RgbdSequence seq = RgbdSequence::open(dir());
  const Eigen::Matrix4d T = trueWorldToMain(dir());
  const cv::Mat depth = seq.readDepthMetres(0);
  const PinholeCamera& camera = seq.camera().intrinsics;
  const FloorFit fit = detectFloor(depth, camera, FloorParams{});
  const PersonMask person = personMask(depth, camera, fit.plane, PersonMaskParams{});
  // The subject point: the centroid of the person's depth points (the visible front).
  const WorldFrame w = worldFrameFromFloor(fit.plane, personCentroid(depth, person.mask, camera));
  const Eigen::Vector3d originError = w.worldToMain.block<3, 1>(0, 3) - T.block<3, 1>(0, 3);
  const double zAngle = std::acos(std::min(1.0, w.worldToMain.block<3, 1>(0, 2).dot(T.block<3, 1>(0, 2)))) * 180 / M_PI;
  std::printf("origin %.1f mm from the generator's (under the pelvis), +z %.3f degrees off\n",
              originError.norm() * 1e3, zAngle);
  EXPECT_LT(originError.norm(), 0.15);  // the visible front lies ~0.1 m before the pelvis
  EXPECT_LT(zAngle, 3.0);
  // The camera centre, in the world frame, stands on +z at the camera's height.
  const Eigen::Vector4d c = w.mainToWorld() * Eigen::Vector4d(0, 0, 0, 1);
  EXPECT_NEAR(c.x(), 0.0, 1e-9);
  EXPECT_NEAR(c.y(), fit.plane.offset, 1e-9);
  EXPECT_GT(c.z(), 2.0);
}

TEST_F(SceneOnTiny, PersonMaskMatchesTheLabelsInEveryFrame) {
  const RgbdSequence seq = RgbdSequence::open(dir());
  const FloorPlane floor =
      detectFloor(seq.readDepthMetres(0), seq.camera().intrinsics, FloorParams{}).plane;
  double worst = 1.0, sum = 0;
  int worstFrame = 0;
  for (int f = 0; f < seq.frameCount(); ++f) {
    const PersonMask m = personMask(seq.readDepthMetres(f), seq.camera().intrinsics, floor,
                                    PersonMaskParams{});
    const double v = iou(m.mask, seq.readGtLabels(f) > 0);
    EXPECT_GE(v, 0.93) << "frame " << f;  // seeds 3, 7 and short 5: worst 0.952, 0.938, 0.942
    if (v < worst) {
      worst = v;
      worstFrame = f;
    }
    sum += v;
  }
  std::printf("IoU with gt/labels > 0: worst %.4f (frame %d), mean %.4f over %d frames\n", worst,
              worstFrame, sum / seq.frameCount(), seq.frameCount());
  EXPECT_GE(sum / seq.frameCount(), 0.95);
}

}  // namespace
}  // namespace simulcap
