// simulcap-convert-tum end to end on a small TUM RGB-D folder made here: lossless depth,
// timestamps, intrinsics options, associations files, resuming, and bad input (exit code
// 2, nothing written). The result must pass simulcap-inspect.

#include <cstdlib>
#include <map>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "CliTest.h"

namespace simulcap::test {
namespace {

constexpr int kW = 64;
constexpr int kH = 48;
constexpr int kFrames = 6;
constexpr double kT0 = 1305031102.160407;

std::string stamp(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

class ConvertTumCli : public CliTest {
 protected:
  fs::path tum() const { return tmp_ / "rgbd_dataset_freiburg1_tiny"; }
  fs::path out() const { return tmp_ / "seq"; }

  static double depthTime(int i) { return kT0 + i / 30.0; }
  static cv::Mat depth(int i) {
    cv::Mat d(kH, kW, CV_16UC1);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x)
        d.at<uint16_t>(y, x) = (x + y) % 7 == 0 ? 0 : 5000 + 37 * x + 11 * y + i;
    }
    return d;
  }

  /// @brief TUM layout: rgb/ and depth/ named by timestamp, rgb.txt and depth.txt with
  /// TUM's three comment lines. Colour lags depth by 4 ms; one extra colour image at the
  /// end has no depth partner.
  void makeTum() {
    fs::create_directories(tum() / "rgb");
    fs::create_directories(tum() / "depth");
    std::string rgbTxt =
        "# color images\n# file: 'rgbd_dataset_freiburg1_tiny.bag'\n# timestamp filename\n";
    std::string depthTxt =
        "# depth maps\n# file: 'rgbd_dataset_freiburg1_tiny.bag'\n# timestamp filename\n";
    for (int i = 0; i <= kFrames; ++i) {
      const std::string tr = stamp(depthTime(i) + 0.004);
      cv::imwrite((tum() / "rgb" / (tr + ".png")).string(),
                  cv::Mat(kH, kW, CV_8UC3, cv::Scalar(i * 30, 60, 90)));
      rgbTxt += tr + " rgb/" + tr + ".png\n";
      if (i == kFrames) break;
      const std::string td = stamp(depthTime(i));
      cv::imwrite((tum() / "depth" / (td + ".png")).string(), depth(i));
      depthTxt += td + " depth/" + td + ".png\n";
    }
    writeAll(tum() / "rgb.txt", rgbTxt);
    writeAll(tum() / "depth.txt", depthTxt);
    writeAll(tum() / "groundtruth.txt", "# other TUM files are ignored\n");
  }

  static std::string depthFile(int i) { return "depth/" + stamp(depthTime(i)) + ".png"; }
  static std::string rgbFile(int i) { return "rgb/" + stamp(depthTime(i) + 0.004) + ".png"; }

  /// @brief Every file below @p dir except stage.json, with its bytes.
  static std::map<std::string, std::string> contents(const fs::path& dir) {
    std::map<std::string, std::string> m;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      if (e.is_regular_file() && e.path().filename() != "stage.json") {
        m[fs::relative(e.path(), dir).string()] = readAll(e.path());
      }
    }
    return m;
  }
};

TEST_F(ConvertTumCli, ConvertsLosslesslyAndInspectAccepts) {
  makeTum();
  const RunResult r = run("convert-tum", {tum().string(), "--output", out().string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out() / "stage.json"));
  EXPECT_FALSE(fs::exists(tmp_ / "seq.partial"));

  const std::string camera = readAll(out() / "camera.json");
  EXPECT_NE(camera.find("\"depth_scale\": 5000"), std::string::npos) << camera;
  EXPECT_NE(camera.find("\"fx\": 525"), std::string::npos) << camera;
  EXPECT_NE(camera.find("\"width\": 64"), std::string::npos) << camera;
  const auto fpsAt = camera.find("\"fps\": ");
  ASSERT_NE(fpsAt, std::string::npos) << camera;
  EXPECT_NEAR(std::atof(camera.c_str() + fpsAt + 7), 30.0, 0.01) << camera;  // median interval

  for (int i = 0; i < kFrames; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", i);
    const cv::Mat d = cv::imread((out() / "depth" / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(d.type(), CV_16UC1);
    EXPECT_EQ(cv::countNonZero(d != depth(i)), 0) << "depth values changed in frame " << i;
    const cv::Mat c = cv::imread((out() / "color" / name).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat src = cv::imread((tum() / rgbFile(i)).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(c.type(), CV_8UC3);
    const cv::Mat diff = c != src;
    EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0) << "colour changed in frame " << i;
  }
  EXPECT_FALSE(fs::exists(out() / "depth" / "000006.png"));  // the unmatched colour image

  std::istringstream ts(readAll(out() / "timestamps.txt"));
  for (int i = 0; i < kFrames; ++i) {
    double t = 0;
    ASSERT_TRUE(ts >> t);
    EXPECT_EQ(stamp(t), stamp(depthTime(i)));
  }

  const RunResult inspect = run("inspect", {out().string()});
  ASSERT_EQ(inspect.code, 0) << inspect.err;
  EXPECT_NE(inspect.out.find("frames: 6\n"), std::string::npos) << inspect.out;
  EXPECT_NE(inspect.out.find("depth scale: 5000"), std::string::npos) << inspect.out;
}

TEST_F(ConvertTumCli, IntrinsicsOptions) {
  makeTum();
  const RunResult r = run("convert-tum", {tum().string(), "--output", out().string(), "--preset",
                                          "fr3", "--fx", "600"});
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string camera = readAll(out() / "camera.json");
  EXPECT_NE(camera.find("\"fx\": 600"), std::string::npos) << camera;
  EXPECT_NE(camera.find("\"fy\": 539.2"), std::string::npos) << camera;
  EXPECT_NE(camera.find("\"cx\": 320.1"), std::string::npos) << camera;

  const RunResult bad =
      run("convert-tum", {tum().string(), "--output", (tmp_ / "b").string(), "--preset", "fr9"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--preset"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(tmp_ / "b"));
}

TEST_F(ConvertTumCli, MaxDtControlsAssociation) {
  makeTum();
  const RunResult r =
      run("convert-tum", {tum().string(), "--output", out().string(), "--max-dt", "0.003"});
  EXPECT_BAD_INPUT(r, "depth.txt", "no colour/depth pair");
  EXPECT_FALSE(fs::exists(out()));
}

TEST_F(ConvertTumCli, UsesAssociationsFile) {
  makeTum();
  // associate.py output, depth first: columns are recognised by their folders.
  std::string assoc;
  for (int i : {4, 0, 2}) {
    assoc += stamp(depthTime(i)) + " " + depthFile(i) + " " + stamp(depthTime(i) + 0.004) + " " +
             rgbFile(i) + "\n";
  }
  writeAll(tum() / "associations.txt", assoc);
  const RunResult r = run("convert-tum", {tum().string(), "--output", out().string()});
  ASSERT_EQ(r.code, 0) << r.err;
  const cv::Mat d = cv::imread((out() / "depth" / "000001.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(cv::countNonZero(d != depth(2)), 0);
  const RunResult inspect = run("inspect", {out().string()});
  ASSERT_EQ(inspect.code, 0) << inspect.err;
  EXPECT_NE(inspect.out.find("frames: 3\n"), std::string::npos) << inspect.out;
}

TEST_F(ConvertTumCli, OutputIsAFile) {
  makeTum();
  writeAll(out(), "precious");
  const auto before = listing(tmp_);
  EXPECT_BAD_INPUT(run("convert-tum", {tum().string(), "--output", out().string()}), "seq",
                   "output path is a file");
  EXPECT_EQ(readAll(out()), "precious");
  EXPECT_EQ(listing(tmp_), before);
}

TEST_F(ConvertTumCli, OutputInsideInputRefused) {
  makeTum();
  const auto before = listing(tmp_);
  EXPECT_BAD_INPUT(run("convert-tum", {tum().string(), "--output", (tum() / "converted").string()}),
                   "converted", "overlaps the input");
  EXPECT_EQ(listing(tmp_), before);
}

TEST_F(ConvertTumCli, MissingImageNamed) {
  makeTum();
  fs::remove(tum() / depthFile(3));
  EXPECT_BAD_INPUT(run("convert-tum", {tum().string(), "--output", out().string()}), depthFile(3),
                   "TUM depth image is missing");
  EXPECT_FALSE(fs::exists(out()));
  EXPECT_FALSE(fs::exists(tmp_ / "seq.partial"));
}

TEST_F(ConvertTumCli, BadDepthImageLeavesNothing) {
  makeTum();
  cv::imwrite((tum() / depthFile(4)).string(), cv::Mat(kH, kW, CV_8UC1, cv::Scalar(7)));
  EXPECT_BAD_INPUT(run("convert-tum", {tum().string(), "--output", out().string()}), depthFile(4),
                   "16-bit single-channel");
  EXPECT_FALSE(fs::exists(out()));
  EXPECT_FALSE(fs::exists(tmp_ / "seq.partial"));
}

TEST_F(ConvertTumCli, ResumedRunEqualsUninterruptedRun) {
  makeTum();
  const RunResult whole =
      run("convert-tum", {tum().string(), "--output", (tmp_ / "whole").string()});
  ASSERT_EQ(whole.code, 0) << whole.err;

  const RunResult killed = run("convert-tum", {tum().string(), "--output", out().string()},
                               "SIMULCAP_ABORT_AFTER_WRITES=6");
  EXPECT_EQ(killed.code, 137) << killed.err;
  EXPECT_FALSE(fs::exists(out()));
  ASSERT_TRUE(fs::exists(tmp_ / "seq.partial"));
  const RunResult resumed = run("convert-tum", {tum().string(), "--output", out().string()});
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("resuming"), std::string::npos) << resumed.err;
  EXPECT_EQ(contents(out()), contents(tmp_ / "whole"));
}

}  // namespace
}  // namespace simulcap::test
