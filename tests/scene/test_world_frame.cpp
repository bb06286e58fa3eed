/// The world frame from a floor and a subject point, and floor.json, on exact numbers.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>

#include "TempDir.h"
#include "base/Error.h"
#include "scene/WorldFrame.h"

namespace simulcap {
namespace {

/// @brief A floor 1.2 m under a camera pitched down by 10 degrees about its x axis.
FloorPlane pitchedFloor() {
  FloorPlane f;
  const Eigen::Matrix3d pitch = Eigen::AngleAxisd(-10.0 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  f.normal = pitch * Eigen::Vector3d(0, -1, 0);
  f.offset = 1.2;
  return f;
}

TEST(WorldFrame, AxesOriginAndCameraFollowTheDefinition) {
  const FloorPlane floor = pitchedFloor();
  const Eigen::Vector3d subject(0.3, 0.1, 2.6);
  const WorldFrame w = worldFrameFromFloor(floor, subject);
  const Eigen::Matrix3d R = w.worldToMain.topLeftCorner<3, 3>();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_LT((R.col(1) - floor.normal).norm(), 1e-12);             // y up along the normal
  const Eigen::Vector3d origin = w.worldToMain.block<3, 1>(0, 3);
  EXPECT_NEAR(floor.height(origin), 0.0, 1e-12);                  // on the floor
  EXPECT_LT((origin - subject).cross(floor.normal).norm(), 1e-12); // under the subject
  // The camera centre in world coordinates: on +z (x = 0), at its height above the floor.
  const Eigen::Vector4d c = w.mainToWorld() * Eigen::Vector4d(0, 0, 0, 1);
  EXPECT_NEAR(c.x(), 0.0, 1e-12);
  EXPECT_NEAR(c.y(), 1.2, 1e-12);
  EXPECT_GT(c.z(), 0.0);
  EXPECT_LT((w.gravity() + floor.normal).norm(), 1e-15);
  EXPECT_LT((w.worldToMain * w.mainToWorld() - Eigen::Matrix4d::Identity()).norm(), 1e-12);
  // The floor of the matrix is the floor it was made from.
  const FloorDifference d = compareFloors(floorOfWorldToMain(w.worldToMain), floor);
  EXPECT_LT(d.angleDeg, 1e-6);
  EXPECT_LT(d.offsetM, 1e-12);
}

TEST(WorldFrame, RejectsACameraStraightAboveTheOriginAndBadNormals) {
  FloorPlane floor;  // normal (0, -1, 0)
  floor.offset = 1.0;
  EXPECT_THROW(worldFrameFromFloor(floor, Eigen::Vector3d(0, 0.5, 0)), std::invalid_argument);
  floor.normal = Eigen::Vector3d(0, -2, 0);
  EXPECT_THROW(worldFrameFromFloor(floor, Eigen::Vector3d(0, 0, 2)), std::invalid_argument);
}

TEST(FloorFile, RoundTripsAndNamesTheProblemOfABadFile) {
  test::TempDir tmp;
  WorldFrame w = worldFrameFromFloor(pitchedFloor(), Eigen::Vector3d(0.3, 0.1, 2.6));
  w.inliers = 1234;
  w.rmsM = 0.004;
  w.sourceFrame = 7;
  const auto file = tmp.path() / "floor.json";
  writeWorldFrame(file, w);
  const WorldFrame r = readWorldFrame(file);
  EXPECT_LT((r.worldToMain - w.worldToMain).norm(), 1e-12);
  EXPECT_LT((r.floor.normal - w.floor.normal).norm(), 1e-15);
  EXPECT_EQ(r.floor.offset, w.floor.offset);
  EXPECT_EQ(r.inliers, 1234);
  EXPECT_EQ(r.sourceFrame, 7);

  const std::string good = [&] {
    std::ifstream in(file);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  auto expectBad = [&](const std::string& text, const std::string& what) {
    const auto bad = tmp.path() / "bad.json";
    std::ofstream(bad) << text;
    try {
      readWorldFrame(bad);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), bad);
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  expectBad(replaced("simulcap-floor", "simulcap-poses"), "format");
  expectBad(replaced("\"offset_m\"", "\"offset\""), "offset_m");
  expectBad(replaced("\"normal\": [", "\"normal\": [2.0, "), "normal");
  expectBad(replaced("\"offset_m\": 1.2", "\"offset_m\": 1.3"), "differs");
  expectBad("{\"format\": ", "invalid JSON");
}

}  // namespace
}  // namespace simulcap
