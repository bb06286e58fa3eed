// simulcap-inspect end to end, on sequences written "by another tool": raw cv::imwrite and
// hand-written JSON, not the project's writer. A valid sequence is accepted; each broken
// variant exits with code 2 and a message naming the file.

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "CliTest.h"

namespace simulcap::test {
namespace {

constexpr int kW = 64;
constexpr int kH = 48;
constexpr int kFrames = 5;

std::string frameName(int i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d.png", i);
  return buf;
}

const char* const kCamera = R"({
  // written by hand, as another tool would
  "width": 64, "height": 48,
  "fx": 58.0, "fy": 58.0, "cx": 31.5, "cy": 23.5,
  "depth_scale": 1000, "fps": 30
})";

std::string referenceCamera(const std::string& transform) {
  return R"({"width": 64, "height": 48, "fx": 58, "fy": 58, "cx": 31.5, "cy": 23.5,
             "depth_scale": 1000, "fps": 30, "T_main_from_cam": )" +
         transform + "}";
}

const char* const kBehind = "[-1, 0, 0, 0,  0, 1, 0, 0,  0, 0, -1, 4.0,  0, 0, 0, 1]";

class InspectCli : public CliTest {
 protected:
  fs::path seq() const { return tmp_ / "seq"; }

  static cv::Mat depth(int i) {
    cv::Mat d(kH, kW, CV_16UC1);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) d.at<uint16_t>(y, x) = (y < 2) ? 0 : 1500 + 5 * x + i;
    }
    return d;
  }
  static cv::Mat color(int i) { return cv::Mat(kH, kW, CV_8UC3, cv::Scalar(20 * i, 100, 200)); }

  /// @brief camera.json, color/, depth/ and, with @p extras, timestamps, ranges, a
  /// reference camera and ground truth.
  void makeSequence(bool extras = false) {
    writeAll(seq() / "camera.json", kCamera);
    fs::create_directories(seq() / "color");
    fs::create_directories(seq() / "depth");
    for (int i = 0; i < kFrames; ++i) {
      cv::imwrite((seq() / "color" / frameName(i)).string(), color(i));
      cv::imwrite((seq() / "depth" / frameName(i)).string(), depth(i));
    }
    if (!extras) return;
    writeAll(seq() / "timestamps.txt", "0.000\n0.033\n0.067\n0.100\n0.150\n");
    writeAll(seq() / "sequence.json", R"({"turnaround": [0, 3], "performance": [3, 5]})");
    writeAll(seq() / "reference/back/camera.json", referenceCamera(kBehind));
    fs::create_directories(seq() / "reference/back/depth");
    fs::create_directories(seq() / "gt/labels");
    std::string frames = "[";
    for (int i = 0; i < kFrames; ++i) {
      cv::imwrite((seq() / "reference/back/depth" / frameName(i)).string(), depth(i) + 700);
      cv::Mat labels(kH, kW, CV_8UC1, cv::Scalar(0));
      labels(cv::Rect(20, 10, 20, 10)).setTo(1);
      labels(cv::Rect(20, 20, 20, 10)).setTo(2);
      labels(cv::Rect(25, 5, 10, 5)).setTo(3);
      cv::imwrite((seq() / "gt/labels" / frameName(i)).string(), labels);
      for (const char* part : {"body", "upper", "lower"}) {
        writeAll(seq() / "gt/mesh" / frameName(i).substr(0, 6) / (std::string(part) + ".ply"),
                 "ply\n");
      }
      frames += i ? ",[" : "[";
      for (int k = 0; k < 24; ++k) frames += (k ? "," : "") + std::string("[0.1, -0.2, 2.5]");
      frames += "]";
    }
    frames += "]";
    std::string names = "[";
    for (int k = 0; k < 24; ++k) names += (k ? ",\"j" : "\"j") + std::to_string(k) + "\"";
    writeAll(seq() / "gt/joints.json", R"({"names": )" + names + R"(], "frames": )" + frames + "}");
    writeAll(seq() / "gt/model_params.json", "{}");  // files beside the documented ones are fine
  }
};

TEST_F(InspectCli, Help) {
  const RunResult r = run("inspect", {"--help"});
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("SEQ_DIR"), std::string::npos) << r.out;
}

TEST_F(InspectCli, AcceptsMinimalSequence) {
  makeSequence();
  const RunResult r = run("inspect", {seq().string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("frames: 5\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("resolution: 64x48"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("depth: 1.500 .. 1.819 m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("valid fraction 0.958"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ground truth: none"), std::string::npos) << r.out;
}

TEST_F(InspectCli, AcceptsFullSequenceAndWritesSheet) {
  makeSequence(true);
  const auto before = listing(seq());
  const fs::path sheet = tmp_ / "previews" / "sheet.png";
  const RunResult r = run("inspect", {seq().string(), "--sheet", sheet.string(), "--frames", "3"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("frames: 5\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("timestamps: 0.000000 .. 0.150000 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("turnaround: [0, 3) (3 frames)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("performance: [3, 5)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("reference cameras: 1\n  back: 64x48"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("centre (0.000, 0.000, 4.000) m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ground truth: joints yes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("labels yes (5 frames)"), std::string::npos) << r.out;
  const cv::Mat image = cv::imread(sheet.string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.type(), CV_8UC3);
  EXPECT_GT(image.cols, 4 * 160);     // colour, depth, labels, reference depth
  EXPECT_EQ(listing(seq()), before);  // nothing written into the input
}

TEST_F(InspectCli, MissingCameraJson) {
  makeSequence();
  fs::remove(seq() / "camera.json");
  EXPECT_BAD_INPUT(run("inspect", {seq().string()}), "seq/camera.json", "missing");
}

TEST_F(InspectCli, TruncatedDepthPng) {
  makeSequence();
  const fs::path f = seq() / "depth" / frameName(3);
  fs::resize_file(f, fs::file_size(f) / 2);
  EXPECT_BAD_INPUT(run("inspect", {seq().string()}), "depth/000003.png", "truncated PNG");
}

TEST_F(InspectCli, EightBitDepth) {
  makeSequence();
  cv::imwrite((seq() / "depth" / frameName(1)).string(), cv::Mat(kH, kW, CV_8UC1, cv::Scalar(90)));
  EXPECT_BAD_INPUT(run("inspect", {seq().string()}), "depth/000001.png", "16-bit single-channel");
}

TEST_F(InspectCli, ColourDepthSizeMismatch) {
  makeSequence();
  cv::imwrite((seq() / "color" / frameName(2)).string(),
              cv::Mat(24, 32, CV_8UC3, cv::Scalar(1, 2, 3)));
  EXPECT_BAD_INPUT(run("inspect", {seq().string()}), "color/000002.png",
                   "colour/depth size mismatch");
}

TEST_F(InspectCli, MissingFrameInTheMiddle) {
  makeSequence();
  fs::remove(seq() / "depth" / frameName(2));
  fs::remove(seq() / "color" / frameName(2));
  EXPECT_BAD_INPUT(run("inspect", {seq().string()}), "depth/000002.png", "frame is missing");
}

TEST_F(InspectCli, BadSequenceRange) {
  makeSequence();
  writeAll(seq() / "sequence.json", R"({"turnaround": [0, 3], "performance": [3, 9]})");
  EXPECT_BAD_INPUT(run("inspect", {seq().string()}), "seq/sequence.json",
                   "\"performance\" = [3, 9)");
  writeAll(seq() / "sequence.json", R"({"turnaround": [3, 1]})");
  EXPECT_BAD_INPUT(run("inspect", {seq().string()}), "seq/sequence.json", "not a range");
}

TEST_F(InspectCli, BadTransform) {
  makeSequence(true);
  const fs::path cam = seq() / "reference/back/camera.json";
  writeAll(cam, referenceCamera("[1, 0, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 2]"));
  EXPECT_BAD_INPUT(run("inspect", {seq().string()}), "reference/back/camera.json",
                   "last row must be 0 0 0 1");
  writeAll(cam, referenceCamera("[1, 0.5, 0, 0,  0, 1, 0, 0,  0, 0, 1, 0,  0, 0, 0, 1]"));
  EXPECT_BAD_INPUT(run("inspect", {seq().string()}), "reference/back/camera.json",
                   "not orthonormal");
  writeAll(cam, referenceCamera("[1, 0, 0, 0]"));
  EXPECT_BAD_INPUT(run("inspect", {seq().string()}), "reference/back/camera.json", "16 numbers");
}

TEST_F(InspectCli, UnknownSetKey) {
  makeSequence();
  const RunResult r = run("inspect", {seq().string(), "--set", "depth.no_such_key=3"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("depth.no_such_key"), std::string::npos) << r.err;
}

TEST_F(InspectCli, SheetPathIsDirectory) {
  makeSequence();
  fs::create_directories(tmp_ / "taken.png");
  const auto before = listing(tmp_);
  EXPECT_BAD_INPUT(run("inspect", {seq().string(), "--sheet", (tmp_ / "taken.png").string()}),
                   "taken.png", "is a directory");
  EXPECT_EQ(listing(tmp_), before);
}

TEST_F(InspectCli, SheetInsideSequenceRefused) {
  makeSequence();
  const auto before = listing(seq());
  EXPECT_BAD_INPUT(run("inspect", {seq().string(), "--sheet", (seq() / "sheet.png").string()}),
                   "sheet.png", "inside the input sequence");
  EXPECT_EQ(listing(seq()), before);
}

TEST_F(InspectCli, NoSheetWhenInputIsBad) {
  makeSequence();
  fs::remove(seq() / "color" / frameName(4));
  const fs::path sheet = tmp_ / "sheet.png";
  EXPECT_BAD_INPUT(run("inspect", {seq().string(), "--sheet", sheet.string()}), "color/000004.png",
                   "frame is missing");
  EXPECT_FALSE(fs::exists(sheet));
}

}  // namespace
}  // namespace simulcap::test
