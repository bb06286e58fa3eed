// simulcap-preview on each artifact type, and its bad inputs.

#include <openvdb/tools/LevelSetSphere.h>

#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "CliTest.h"
#include "io/ExrIO.h"
#include "io/PlyIO.h"
#include "mesh/TriMesh.h"
#include "volume/VdbIO.h"

namespace simulcap::test {
namespace {

using Preview = CliTest;

/// @brief Pixels that differ from the preview background (dark grey 40).
int drawnPixels(const cv::Mat& img) {
  int n = 0;
  for (int v = 0; v < img.rows; ++v) {
    for (int u = 0; u < img.cols; ++u) {
      if (img.at<cv::Vec3b>(v, u) != cv::Vec3b(40, 40, 40)) ++n;
    }
  }
  return n;
}

TEST_F(Preview, MeshTurntable) {
  writePly(tmp_ / "ball.ply", makeUvSphere(Vec3f(0, 0, 2), 0.3f, 24, 48));
  const RunResult r = run("preview", {(tmp_ / "ball.ply").string(), "--png",
                                      (tmp_ / "ball.png").string(), "--views", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  const cv::Mat img = cv::imread((tmp_ / "ball.png").string());
  ASSERT_EQ(img.cols, 2 * 360);
  ASSERT_EQ(img.rows, 480);
  // The preview camera (f = 1.2 * 480) stands at d = max(r_h f / (0.45 * 360),
  // r_v f / (0.45 * 480)) + r_h from the centre, r_h = 0.3 sqrt(2) and r_v = 0.3 the
  // bounding box's horizontal and vertical half-extents; a ball of radius r seen from
  // there covers a disc of radius f r / sqrt(d^2 - r^2) pixels.
  const double f = 1.2 * 480, rb = 0.3, rh = rb * std::sqrt(2.0);
  const double d = std::max(rh * f / (0.45 * 360), rb * f / (0.45 * 480)) + rh;
  const double disc = M_PI * std::pow(f * rb / std::sqrt(d * d - rb * rb), 2);
  const int perView = drawnPixels(img) / 2;
  EXPECT_NEAR(perView, disc, 0.02 * disc);
}

TEST_F(Preview, DepthExrAndNanExr) {
  cv::Mat depth(48, 64, CV_32FC1, cv::Scalar(2.0f));
  writeDepthExr(tmp_ / "depth.exr", depth);
  EXPECT_EQ(
      run("preview", {(tmp_ / "depth.exr").string(), "--png", (tmp_ / "d.png").string()}).code, 0);
  EXPECT_TRUE(fs::exists(tmp_ / "d.png"));

  depth.at<float>(5, 7) = std::numeric_limits<float>::quiet_NaN();
  writeDepthExr(tmp_ / "nan.exr", depth);
  const RunResult r =
      run("preview", {(tmp_ / "nan.exr").string(), "--png", (tmp_ / "n.png").string()});
  EXPECT_BAD_INPUT(r, "nan.exr", "NaN or Inf at pixel (7, 5)");
  EXPECT_FALSE(fs::exists(tmp_ / "n.png"));
}

TEST_F(Preview, VolumeSlices) {
  auto sphere = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(
      0.3f, openvdb::Vec3f(0, 0, 0), 0.02f);
  sphere->setName("tsdf");
  writeVdb(tmp_ / "tsdf.vdb", {sphere});
  const RunResult r =
      run("preview", {(tmp_ / "tsdf.vdb").string(), "--png", (tmp_ / "v.png").string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GT(drawnPixels(cv::imread((tmp_ / "v.png").string())), 1000);
}

TEST_F(Preview, BadInputs) {
  writeAll(tmp_ / "broken.ply",
           "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n");
  EXPECT_EQ(
      run("preview", {(tmp_ / "broken.ply").string(), "--png", (tmp_ / "b.png").string()}).code, 2);
  writeAll(tmp_ / "notes.txt", "hello");
  EXPECT_BAD_INPUT(
      run("preview", {(tmp_ / "notes.txt").string(), "--png", (tmp_ / "t.png").string()}),
      "notes.txt", "unknown artifact type");
  EXPECT_BAD_INPUT(
      run("preview", {(tmp_ / "absent.ply").string(), "--png", (tmp_ / "a.png").string()}),
      "absent.ply", "missing");
  writeAll(tmp_ / "self.png", "not really a png");
  EXPECT_BAD_INPUT(
      run("preview", {(tmp_ / "self.png").string(), "--png", (tmp_ / "self.png").string()}),
      "self.png", "outputs never overwrite inputs");
  EXPECT_EQ(readAll(tmp_ / "self.png"), "not really a png");
  fs::create_directories(tmp_ / "dir.png");
  writePly(tmp_ / "ok.ply", makeQuad(Vec3f(0, 0, 2), Vec3f(0, 0, -1), 1.0f, 2));
  EXPECT_BAD_INPUT(
      run("preview", {(tmp_ / "ok.ply").string(), "--png", (tmp_ / "dir.png").string()}), "dir.png",
      "is a directory");
  EXPECT_EQ(listing(tmp_),
            (std::set<std::string>{"broken.ply", "notes.txt", "self.png", "dir.png", "ok.ply"}));
}

}  // namespace
}  // namespace simulcap::test
