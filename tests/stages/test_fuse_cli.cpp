// simulcap-fuse (part 1) on the shared tiny sequence with the ground-truth poses (the
// track-body oracle) and parse's labels: the artifact's files, a closed surface near the
// camera where the person stands, identical files after a kill, and bad input (missing or
// mis-sized labels, a wrong body, poses of another body, a frame without valid depth);
// simulcap-oracle fuse writes the same files from gt/ alone.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "TinySequenceCliTest.h"
#include "base/Files.h"
#include "base/Json.h"
#include "io/PlyIO.h"
#include "io/RgbdSequence.h"

namespace simulcap::test {
namespace {

class FuseCli : public TinySequenceCliTest {
 protected:
  void SetUp() override {
    TinySequenceCliTest::SetUp();
    ASSERT_EQ(run("oracle", {"track-body", seq_.string(), "--output", (tmp_ / "run/track-body").string(), "--quiet"}).code, 0);
    ASSERT_EQ(run("oracle", {"parse", seq_.string(), "--output", (tmp_ / "run/parse").string(), "--quiet"}).code, 0);
  }
  std::vector<std::string> args(const std::string& out) const {
    return {seq_.string(), "--parse", (tmp_ / "run/parse").string(), "--floor", (tmp_ / "run/track-body/floor.json").string(),
            "--poses", (tmp_ / "run/track-body/poses.json").string(), "--body", (tmp_ / "run/track-body/body.body").string(),
            "--set", "fuse.checkpoint_every=4", "--output", (tmp_ / out).string(), "--quiet"};
  }
};

TEST_F(FuseCli, FusesTheTurnAroundAndResumesToTheSameFiles) {
  const RunResult r = run("fuse", args("a"));
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"tsdf.vdb", "parsing.vdb", "surface.ply", "report.json", "surface.png", "slices.png", "stage.json"}) {
    EXPECT_TRUE(fs::is_regular_file(tmp_ / "a" / f)) << f;
  }
  const TriMesh surface = readPly(tmp_ / "a/surface.ply");
  ASSERT_GT(surface.vertices.size(), 10000u);
  Eigen::Vector3f lo = surface.vertices[0], hi = lo;
  for (const Vec3f& v : surface.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  EXPECT_GT(hi.y() - lo.y(), 1.4f);  // a standing person's height, camera y down
  EXPECT_LT(hi.y() - lo.y(), 2.1f);
  EXPECT_GT(lo.z(), 1.5f);            // in front of the camera, 2.5 m away
  EXPECT_LT(hi.z(), 3.5f);
  const OrderedJson report = readJsonFile(tmp_ / "a/report.json");
  EXPECT_EQ(static_cast<int>(report["per_frame"].size()), RgbdSequence::open(seq_).turnaround()->size());

  EXPECT_NE(run("fuse", args("b"), "SIMULCAP_ABORT_AFTER_WRITES=1").code, 0);
  ASSERT_EQ(run("fuse", args("b")).code, 0);
  for (const char* f : {"tsdf.vdb", "parsing.vdb", "surface.ply"}) {
    EXPECT_TRUE(readAll(tmp_ / "a" / f) == readAll(tmp_ / "b" / f)) << f;
  }
  // simulcap-oracle fuse takes the same poses, body and floor from gt/ itself.
  const RunResult o = run("oracle", {"fuse", seq_.string(), "--parse", (tmp_ / "run/parse").string(), "--output",
                                     (tmp_ / "c").string(), "--quiet"});
  ASSERT_EQ(o.code, 0) << o.err;
  for (const char* f : {"tsdf.vdb", "parsing.vdb", "surface.ply"}) {
    EXPECT_TRUE(readAll(tmp_ / "a" / f) == readAll(tmp_ / "c" / f)) << f;
  }
  EXPECT_BAD_INPUT(run("oracle", {"fuse", seq_.string(), "--parse", (tmp_ / "nowhere").string(), "--output",
                                  (tmp_ / "d").string(), "--quiet"}),
                   "labels", "missing");
}

TEST_F(FuseCli, BadInputExitsTwoNamingTheFileAndWritesNothing) {
  std::vector<std::string> a = args("o");
  a[2] = (tmp_ / "nowhere").string();  // --parse without labels
  EXPECT_BAD_INPUT(run("fuse", a), "labels", "missing");
  a = args("o");
  a[8] = (tmp_ / "run/parse/floor.json").string();  // --body: not a body file
  EXPECT_BAD_INPUT(run("fuse", a), "floor.json", "");
  // Poses for another body: the default body with the oracle's poses of the true body.
  ASSERT_EQ(run("body", {"make-default", "--output", (tmp_ / "default").string(), "--quiet"}).code, 0);
  a = args("o");
  a[8] = (tmp_ / "default/default.body").string();
  EXPECT_BAD_INPUT(run("fuse", a), "poses.json", "");
  // Labels of another size.
  fs::copy(tmp_ / "run/parse", tmp_ / "small", fs::copy_options::recursive);
  const fs::path label = tmp_ / "small/labels" / frameFileName(RgbdSequence::open(seq_).turnaround()->first + 2, ".png");
  cv::imwrite(label.string(), cv::Mat(10, 10, CV_8UC1, cv::Scalar(1)));
  a = args("o");
  a[2] = (tmp_ / "small").string();
  EXPECT_BAD_INPUT(run("fuse", a), label.filename().string(), "size");
  // A turn-around frame without valid depth: the sequence linked, one depth image zero.
  const fs::path zero = tmp_ / "zero";
  fs::create_directories(zero / "depth");
  for (const auto& e : fs::directory_iterator(seq_)) {
    if (e.path().filename() != "depth") fs::create_symlink(e.path(), zero / e.path().filename());
  }
  for (const auto& e : fs::directory_iterator(seq_ / "depth")) fs::create_symlink(e.path(), zero / "depth" / e.path().filename());
  const fs::path empty = zero / "depth" / frameFileName(RgbdSequence::open(seq_).turnaround()->first + 3, ".png");
  const cv::Mat like = cv::imread(fs::read_symlink(empty).string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(like.empty());
  fs::remove(empty);
  cv::imwrite(empty.string(), cv::Mat::zeros(like.size(), like.type()));
  a = args("o");
  a[0] = zero.string();
  EXPECT_BAD_INPUT(run("fuse", a), empty.filename().string(), "");
  EXPECT_FALSE(fs::exists(tmp_ / "o"));
}

}  // namespace
}  // namespace simulcap::test
