/// The floor and the person mask on a ray-cast scene with exact depth (RayCastScene.h), plus
/// a speck of flying pixels and a hole without measurement.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <vector>

#include "RayCastScene.h"
#include "scene/FloorDetection.h"
#include "scene/PersonMask.h"

namespace simulcap {
namespace {

using test::Scene;

TEST(FloorDetection, FindsTheExactFloorAndNotTheBiggerWall) {
  const Scene scene(-5.0, 0.0, false);  // floor and wall only
  const int floorPx = cv::countNonZero(scene.ids == 0), wallPx = cv::countNonZero(scene.ids == 4);
  ASSERT_GT(wallPx, floorPx);  // the wall is the biggest plane
  FloorParams p;
  p.maxDepthM = 8.0f;          // the wall is in range
  const FloorFit fit = detectFloor(scene.depth, scene.camera, p);
  const FloorDifference d = compareFloors(fit.plane, scene.trueFloor());
  EXPECT_LT(d.angleDeg, 1e-3);
  EXPECT_LT(d.offsetM, 1e-5);
  EXPECT_LT(fit.rmsM, 1e-5);
  EXPECT_NEAR(fit.inliers, floorPx, 0.01 * floorPx);
  // Same frame, same floor.
  const FloorFit again = detectFloor(scene.depth, scene.camera, p);
  EXPECT_EQ(again.plane.normal, fit.plane.normal);
  EXPECT_EQ(again.plane.offset, fit.plane.offset);
}

TEST(FloorDetection, RefusesAFloorTiltedBeyondTheLimitAndFramesWithoutOne) {
  const Scene rolled(-10.0, 40.0, false);  // the floor's normal 40 degrees off the camera's -y
  FloorParams p;
  EXPECT_THROW(detectFloor(rolled.depth, rolled.camera, p), std::runtime_error);
  p.maxTiltDeg = 45.0;
  const FloorFit fit = detectFloor(rolled.depth, rolled.camera, p);
  EXPECT_LT(compareFloors(fit.plane, rolled.trueFloor()).angleDeg, 1e-3);
  const Scene level(25.0);  // pitched up: no floor in view
  ASSERT_EQ(cv::countNonZero(level.ids == 0), 0);
  EXPECT_THROW(detectFloor(level.depth, level.camera, FloorParams{}), std::runtime_error);
  EXPECT_THROW(detectFloor(cv::Mat(10, 10, CV_32FC1), level.camera, FloorParams{}),
               std::invalid_argument);
}

TEST(PersonMask, IsThePersonAndItsHiddenPartNotTheFloorWallPostOrSpeck) {
  Scene scene;
  const PersonMaskParams p;
  cv::Mat person = (scene.ids == 1) | (scene.ids == 2);
  ASSERT_GT(cv::countNonZero(scene.ids == 2), 200) << "the far arm shows beside the person";
  // A hole without measurement inside the person, and a speck of flying pixels (depth
  // between the person and the wall) three pixels off the silhouette.
  cv::Rect box;
  {
    std::vector<cv::Point> pts;
    cv::findNonZero(scene.ids == 1, pts);
    box = cv::boundingRect(pts);
  }
  const cv::Point c(box.x + box.width / 2, box.y + box.height / 2);
  scene.depth(cv::Rect(c.x - 2, c.y - 2, 5, 5)).setTo(0.0f);
  const int speckU = box.x - 4;
  scene.depth(cv::Rect(speckU - 1, c.y, 2, 2)).setTo(3.0f);
  const PersonMask m = personMask(scene.depth, scene.camera, scene.trueFloor(), p);

  // Every person pixel higher than the floor clearance is in; nothing beyond one ring of
  // non-floor pixels around the person is.
  const cv::Mat high = scene.height > float(p.floorClearanceM + 1e-3);
  EXPECT_EQ(cv::countNonZero(person & high & ~m.mask), 0);
  cv::Mat ring;
  cv::dilate(person, ring, cv::getStructuringElement(cv::MORPH_CROSS, cv::Size(3, 3)));
  EXPECT_EQ(cv::countNonZero(m.mask & ~ring), 0);
  EXPECT_EQ(cv::countNonZero(m.mask & (scene.ids == 3)), 0) << "the post";
  EXPECT_EQ(m.mask.at<std::uint8_t>(c.y, speckU), 0) << "the flying-pixel speck";
  EXPECT_EQ(cv::countNonZero(m.mask(cv::Rect(c.x - 2, c.y - 2, 5, 5))), 25) << "the hole";

  // Without the attachment the hidden part is lost; a tiny min_pixels aside, no person
  // bigger than the frame can exist.
  PersonMaskParams alone = p;
  alone.attachGapM = 0.0;
  const PersonMask a = personMask(scene.depth, scene.camera, scene.trueFloor(), alone);
  EXPECT_GT(cv::countNonZero((scene.ids == 2) & high & ~a.mask), 100);
  PersonMaskParams huge = p;
  huge.minPixels = 640 * 480;
  EXPECT_THROW(personMask(scene.depth, scene.camera, scene.trueFloor(), huge), std::runtime_error);
}

TEST(DropNearFloor, ClearsPointsBelowTheClearanceOnly) {
  const PinholeCamera camera{640, 480, 525, 525, 319.5, 239.5};
  FloorPlane floor;  // y down: the floor 1 m below the camera, normal up (-y)
  floor.normal = Eigen::Vector3d(0, -1, 0);
  floor.offset = 1.0;
  cv::Mat depth(480, 640, CV_32FC1, cv::Scalar(0));
  auto put = [&](int v, double height) {  // the depth at row v whose point lies @p height above the floor
    const double d = (1.0 - height) * camera.fy / (v - camera.cy);
    depth.at<float>(v, 320) = static_cast<float>(d);
  };
  put(400, 0.02);
  put(420, 0.05);
  depth.at<float>(100, 100) = 2.0f;  // far above the floor
  dropNearFloor(depth, camera, floor, 0.03);
  EXPECT_EQ(depth.at<float>(400, 320), 0.0f);
  EXPECT_GT(depth.at<float>(420, 320), 0.0f);
  EXPECT_EQ(depth.at<float>(100, 100), 2.0f);
}

}  // namespace
}  // namespace simulcap
