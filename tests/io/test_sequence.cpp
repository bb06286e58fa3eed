// RGBD sequence layout: writer -> reader round trip, and every validation error names the
// file and the problem. Also the TUM list/association parsing and the preview images.

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <functional>

#include <opencv2/imgcodecs.hpp>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Json.h"
#include "image/Colorize.h"
#include "image/ContactSheet.h"
#include "io/JointTrack.h"
#include "io/RgbdSequence.h"
#include "io/TumImport.h"

#include "Expect.h"
#include "TempDir.h"

namespace simulcap {
namespace {

constexpr int kW = 64;
constexpr int kH = 48;
constexpr int kFrames = 4;

class SequenceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("simulcap_seq_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static CameraInfo camera() {
    CameraInfo c;
    c.intrinsics.width = kW;
    c.intrinsics.height = kH;
    c.intrinsics.fx = 60.5;
    c.intrinsics.fy = 61.25;
    c.intrinsics.cx = 31.5;
    c.intrinsics.cy = 23.5;
    c.depthScale = 1000;
    c.fps = 30;
    return c;
  }
  static cv::Mat depth(int frame) {
    cv::Mat d(kH, kW, CV_16UC1);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) d.at<uint16_t>(y, x) = (x < 4) ? 0 : 800 + 10 * x + y + frame;
    }
    return d;
  }
  static cv::Mat color(int frame) {
    cv::Mat c(kH, kW, CV_8UC3);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) c.at<cv::Vec3b>(y, x) = cv::Vec3b(x * 3, y * 5, frame * 40);
    }
    return c;
  }
  static cv::Mat labels(int frame) {
    cv::Mat l(kH, kW, CV_8UC1, cv::Scalar(0));
    l(cv::Rect(10, 5, 20, 10)).setTo(1);
    l(cv::Rect(10, 15, 20, 10)).setTo(2);
    l(cv::Rect(12, 0, 8, 5)).setTo(3);
    return l;
  }
  /// @brief A complete sequence: frames, timestamps, ranges, a reference camera, gt.
  void writeSequence(bool extras = true) {
    RgbdSequenceWriter w(FileSink::folder(dir_), camera());
    for (int i = 0; i < kFrames; ++i) w.writeFrame(i, color(i), depth(i));
    if (!extras) return;
    w.writeTimestamps({10.0, 10.0 + 1.0 / 30, 10.1, 10.25});
    w.writeRanges(FrameRange{0, 2}, FrameRange{2, 4});
    CameraInfo ref = camera();
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() << -1, 0, 0, 0, 1, 0, 0, 0, -1;  // behind, facing back
    T.topRightCorner<3, 1>() << 0, 0, 4;
    ref.T_main_from_cam = T;
    w.writeReferenceCamera("back", ref);
    for (int i = 0; i < kFrames; ++i) w.writeReferenceFrame("back", i, depth(i) + 1000);
    std::vector<std::array<Eigen::Vector3d, 24>> joints(kFrames);
    std::vector<std::string> names;
    for (int k = 0; k < 24; ++k) names.push_back("joint" + std::to_string(k));
    for (int i = 0; i < kFrames; ++i) {
      for (int k = 0; k < 24; ++k)
        joints[i][k] = Eigen::Vector3d(0.01 * k, -0.1 * i, 2.0 + 1e-7 * k);
    }
    w.writeGtJoints(names, joints);
    for (int i = 0; i < kFrames; ++i) {
      w.writeGtLabels(i, labels(i));
      for (const char* part : kGtMeshParts) {
        w.sink().write(rgbd_layout::gtMeshFile(i, part),
                       [](const fs::path& tmp) { std::ofstream(tmp) << "ply\n"; });
      }
    }
  }
  void writeText(const std::string& rel, const std::string& text) {
    fs::create_directories((dir_ / rel).parent_path());
    std::ofstream(dir_ / rel, std::ios::binary) << text;
  }
  fs::path p(const std::string& rel) const { return dir_ / rel; }

  /// @brief Expects @p fn to throw an InputError whose file ends with @p file and whose
  /// problem contains @p problem.
  void expectInputError(const std::function<void()>& fn, const std::string& file,
                        const std::string& problem) {
    try {
      fn();
      ADD_FAILURE() << "no InputError; expected " << file << ": " << problem;
    } catch (const InputError& e) {
      const std::string f = e.file().string();
      EXPECT_TRUE(f.size() >= file.size() &&
                  f.compare(f.size() - file.size(), file.size(), file) == 0)
          << "file " << f << " does not end with " << file << " (" << e.what() << ")";
      EXPECT_NE(e.problem().find(problem), std::string::npos)
          << "problem \"" << e.problem() << "\" lacks \"" << problem << "\"";
    }
  }
  void expectOpenError(const std::string& file, const std::string& problem) {
    expectInputError([&] { RgbdSequence::open(dir_); }, file, problem);
  }
  void expectValidateError(const std::string& file, const std::string& problem) {
    expectInputError([&] { RgbdSequence::open(dir_).validateFull(); }, file, problem);
  }

  fs::path dir_;
};

bool equal(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() &&
         cv::countNonZero(a.reshape(1) != b.reshape(1)) == 0;
}

// ---------------------------------------------------------------------------------------
// Round trip

TEST_F(SequenceTest, WriterReaderRoundTrip) {
  writeSequence();
  const RgbdSequence seq = RgbdSequence::open(dir_);
  ASSERT_EQ(seq.frameCount(), kFrames);
  const CameraInfo c = seq.camera();
  EXPECT_EQ(c.intrinsics.width, kW);
  EXPECT_EQ(c.intrinsics.height, kH);
  EXPECT_EQ(c.intrinsics.fx, 60.5);
  EXPECT_EQ(c.intrinsics.fy, 61.25);
  EXPECT_EQ(c.intrinsics.cx, 31.5);
  EXPECT_EQ(c.intrinsics.cy, 23.5);
  EXPECT_EQ(c.depthScale, 1000);
  EXPECT_EQ(c.fps, 30);
  EXPECT_FALSE(c.T_main_from_cam);
  for (int i = 0; i < kFrames; ++i) {
    EXPECT_TRUE(equal(seq.readDepth(i), depth(i))) << i;
    EXPECT_TRUE(equal(seq.readColor(i), color(i))) << i;
    EXPECT_TRUE(equal(seq.readGtLabels(i), labels(i))) << i;
  }
  const cv::Mat m = seq.readDepthMetres(1);
  ASSERT_EQ(m.type(), CV_32FC1);
  EXPECT_FLOAT_EQ(m.at<float>(3, 10), (800 + 100 + 3 + 1) / 1000.0f);
  EXPECT_EQ(m.at<float>(3, 0), 0.0f);

  ASSERT_TRUE(seq.hasTimestamps());
  EXPECT_EQ(seq.timestamps()[1], 10.0 + 1.0 / 30);  // exact: shortest round-trip text
  EXPECT_DOUBLE_EQ(seq.frameInterval(0), 1.0 / 30);
  EXPECT_NEAR(seq.frameInterval(3), 0.15, 1e-12);
  EXPECT_DOUBLE_EQ(seq.frameTime(2), 10.1);
  ASSERT_TRUE(seq.turnaround() && seq.performance());
  EXPECT_EQ(seq.turnaround()->first, 0);
  EXPECT_EQ(seq.turnaround()->end, 2);
  EXPECT_EQ(seq.performance()->first, 2);
  EXPECT_EQ(seq.performance()->end, 4);

  ASSERT_EQ(seq.references().size(), 1u);
  const RgbdStream& ref = seq.reference("back");
  EXPECT_FALSE(ref.hasColor());
  ASSERT_TRUE(ref.camera().T_main_from_cam);
  EXPECT_EQ((*ref.camera().T_main_from_cam)(2, 3), 4.0);
  EXPECT_EQ((*ref.camera().T_main_from_cam)(0, 0), -1.0);
  EXPECT_TRUE(equal(ref.readDepth(2), depth(2) + 1000));
  EXPECT_THROW(seq.reference("front"), InputError);

  const GroundTruthInfo& gt = seq.groundTruth();
  EXPECT_TRUE(gt.joints && gt.meshes && gt.labels);
  EXPECT_EQ(gt.jointNames.at(5), "joint5");
  ASSERT_EQ(seq.gtJoints().size(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(seq.gtJoints()[3][23], Eigen::Vector3d(0.01 * 23, -0.1 * 3, 2.0 + 1e-7 * 23));
  EXPECT_TRUE(fs::exists(seq.gtMeshPath(3, "lower")));

  const SequenceStats s = seq.validateFull();
  EXPECT_DOUBLE_EQ(s.main.minM, (800 + 40 + 0) / 1000.0);
  EXPECT_DOUBLE_EQ(s.main.maxM, (800 + 630 + 47 + 3) / 1000.0);
  EXPECT_DOUBLE_EQ(s.main.validFraction, (kW - 4) / static_cast<double>(kW));
  ASSERT_EQ(s.references.size(), 1u);
  EXPECT_DOUBLE_EQ(s.references[0].minM, 1.0);  // x < 4: 0 + 1000
  EXPECT_EQ(s.labelPixels[1], kFrames * 200);
  EXPECT_EQ(s.labelPixels[3], kFrames * 40);

  const std::string summary = sequenceSummary(seq, s);
  EXPECT_NE(summary.find("frames: 4\n"), std::string::npos) << summary;
  EXPECT_NE(summary.find("turnaround: [0, 2)"), std::string::npos) << summary;
  EXPECT_NE(summary.find("back: 64x48"), std::string::npos) << summary;
}

TEST_F(SequenceTest, MinimalSequenceUsesFps) {
  writeSequence(false);
  const RgbdSequence seq = RgbdSequence::open(dir_);
  EXPECT_FALSE(seq.hasTimestamps());
  EXPECT_DOUBLE_EQ(seq.frameInterval(2), 1.0 / 30);
  EXPECT_DOUBLE_EQ(seq.frameTime(3), 0.1);
  EXPECT_FALSE(seq.turnaround());
  EXPECT_TRUE(seq.references().empty());
  EXPECT_FALSE(seq.groundTruth().any());
  EXPECT_THROW(seq.readDepth(kFrames), std::out_of_range);
}

TEST_F(SequenceTest, WriterResumesAndRejectsWrongImages) {
  RgbdSequenceWriter w(FileSink::folder(dir_), camera());
  EXPECT_FALSE(w.hasFrame(0));
  w.writeFrame(0, color(0), depth(0));
  EXPECT_TRUE(w.hasFrame(0));
  EXPECT_THROW(w.writeFrame(1, color(1), cv::Mat(kH, kW, CV_8UC1)), std::invalid_argument);
  EXPECT_THROW(w.writeFrame(1, cv::Mat(10, 10, CV_8UC3), depth(1)), std::invalid_argument);
  EXPECT_FALSE(fs::exists(p("depth/000001.png")));
}

TEST_F(SequenceTest, CameraJsonRoundTrip) {
  CameraInfo c = camera();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T(0, 3) = 0.125;
  c.T_main_from_cam = T;
  writeCameraJson(p("cam.json"), c);
  const CameraInfo r = readCameraJson(p("cam.json"), true);
  EXPECT_EQ(r.intrinsics.fy, c.intrinsics.fy);
  EXPECT_EQ(*r.T_main_from_cam, T);
}

// ---------------------------------------------------------------------------------------
// Structure errors (open)

TEST_F(SequenceTest, MissingFolderOrCamera) {
  expectInputError([&] { RgbdSequence::open(dir_ / "nope"); }, "nope", "missing");
  writeSequence(false);
  fs::remove(p("camera.json"));
  expectOpenError("camera.json", "missing");
}

TEST_F(SequenceTest, CameraJsonErrors) {
  writeSequence(false);
  const std::string base =
      R"("width": 64, "height": 48, "fx": 60, "fy": 60, "cx": 31.5, "cy": 23.5, )";
  writeText("camera.json", "{" + base + R"("depth_scale": 1000})");
  expectOpenError("camera.json", "missing field \"fps\"");
  writeText("camera.json", "{" + base + R"("depth_scale": 1000, "fps": 30, "k1": 0.1})");
  expectOpenError("camera.json", "unknown field \"k1\"");
  writeText("camera.json", "{" + base + R"("depth_scale": -1, "fps": 30})");
  expectOpenError("camera.json", "depth_scale must be positive");
  writeText("camera.json", "{" + base + R"("depth_scale": 1000, "fps": "30"})");
  expectOpenError("camera.json", "\"fps\" has the wrong type");
  writeText(
      "camera.json",
      R"({"width": 64, "height": 48, "fx": 0, "fy": 60, "cx": 31.5, "cy": 23.5, "depth_scale": 1000, "fps": 30})");
  expectOpenError("camera.json", "fx and fy must be positive");
  writeText(
      "camera.json",
      "{" + base +
          R"("depth_scale": 1000, "fps": 30, "T_main_from_cam": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]})");
  expectOpenError("camera.json", "not the main camera");
  writeText("camera.json", "{" + base + "\"depth_scale\": 1000,");
  expectOpenError("camera.json", "invalid JSON");
}

TEST_F(SequenceTest, MissingFrameInTheMiddle) {
  writeSequence(false);
  fs::remove(p("depth/000002.png"));
  expectOpenError("depth/000002.png", "frame is missing");
}

TEST_F(SequenceTest, ColourFramesMustMatchDepth) {
  writeSequence(false);
  fs::remove(p("color/000003.png"));
  expectOpenError("color/000003.png", "frame is missing");
  fs::copy_file(p("color/000002.png"), p("color/000003.png"));
  fs::copy_file(p("color/000002.png"), p("color/000004.png"));
  expectOpenError("color/000004.png", "extra frame");
  fs::remove(p("color/000004.png"));
  fs::remove_all(p("color"));
  expectOpenError("color", "colour folder is missing");
}

TEST_F(SequenceTest, MisnamedFrameAndEmptyFolder) {
  writeSequence(false);
  fs::copy_file(p("depth/000000.png"), p("depth/12.png"));
  expectOpenError("depth/12.png", "not named like a frame");
  fs::remove(p("depth/12.png"));
  fs::copy_file(p("depth/000000.png"), p("depth/.000000.tmp99.png"));  // hidden: ignored
  std::ofstream(p("depth/notes.txt")) << "other files are ignored";
  EXPECT_EQ(RgbdSequence::open(dir_).frameCount(), kFrames);
  for (int i = 0; i < kFrames; ++i) fs::remove(p("depth/" + frameFileName(i, ".png")));
  expectOpenError("depth", "holds no frames");
}

TEST_F(SequenceTest, TimestampErrors) {
  writeSequence(false);
  writeText("timestamps.txt", "0\n0.1\n0.2\n");
  expectOpenError("timestamps.txt", "holds 3 times but the sequence has 4 frames");
  writeText("timestamps.txt", "0\n0.1\n0.1\n0.3\n");
  expectOpenError("timestamps.txt", "line 3");
  writeText("timestamps.txt", "0\n0.1\nabc\n0.3\n");
  expectOpenError("timestamps.txt", "expected one time in seconds");
  writeText("timestamps.txt", "# seconds\n0\n0.1\n\n0.2\n0.3\n");
  EXPECT_DOUBLE_EQ(RgbdSequence::open(dir_).frameInterval(1), 0.1);
}

TEST_F(SequenceTest, SequenceJsonRangeErrors) {
  writeSequence(false);
  writeText("sequence.json", R"({"turnaround": [2, 2]})");
  expectOpenError("sequence.json", "\"turnaround\" = [2, 2) is not a range");
  writeText("sequence.json", R"({"performance": [1, 5]})");
  expectOpenError("sequence.json", "\"performance\" = [1, 5)");
  writeText("sequence.json", R"({"performance": [-1, 2]})");
  expectOpenError("sequence.json", "not a range");
  writeText("sequence.json", R"({"performance": [0, 1, 2]})");
  expectOpenError("sequence.json", "two integers");
  writeText("sequence.json", R"({"performance": [0.5, 2]})");
  expectOpenError("sequence.json", "two integers");
  writeText("sequence.json", R"({"turnaround": [0, 4], "performance": [1, 4]})");
  EXPECT_EQ(RgbdSequence::open(dir_).performance()->size(), 3);
}

TEST_F(SequenceTest, ReferenceTransformErrors) {
  writeSequence();
  const std::string cam =
      R"("width": 64, "height": 48, "fx": 60, "fy": 60, "cx": 31.5, "cy": 23.5, "depth_scale": 1000, "fps": 30)";
  const std::string file = "reference/back/camera.json";
  writeText(file, "{" + cam + "}");
  expectOpenError(file, "missing field \"T_main_from_cam\"");
  writeText(file, "{" + cam + R"(, "T_main_from_cam": [1,0,0,0, 0,1,0,0, 0,0,1,0])" + "}");
  expectOpenError(file, "16 numbers");
  writeText(file, "{" + cam + R"(, "T_main_from_cam": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1])" + "}");
  expectOpenError(file, "last row must be 0 0 0 1");
  writeText(file, "{" + cam + R"(, "T_main_from_cam": [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1])" + "}");
  expectOpenError(file, "not orthonormal");
  writeText(file,
            "{" + cam + R"(, "T_main_from_cam": [-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1])" + "}");
  expectOpenError(file, "determinant +1");
  writeText(file,
            "{" + cam + R"(, "T_main_from_cam": [0,-1,0,0.5, 1,0,0,0, 0,0,1,3, 0,0,0,1])" + "}");
  EXPECT_EQ(RgbdSequence::open(dir_).references().size(), 1u);
}

TEST_F(SequenceTest, ReferenceFrameCountMustMatch) {
  writeSequence();
  fs::remove(p("reference/back/depth/000003.png"));
  expectOpenError("reference/back/depth/000003.png", "frame is missing");
  fs::remove_all(p("reference/back/depth"));
  expectOpenError("reference/back/depth", "missing");
  fs::create_directories(p("reference/side"));
  fs::remove_all(p("reference/back"));
  expectOpenError("reference/side/camera.json", "missing");
}

TEST_F(SequenceTest, GroundTruthStructureErrors) {
  writeSequence();
  const std::string joints = "gt/joints.json";
  const OrderedJson good = readJsonFile(p(joints));
  auto writeJoints = [&](const std::function<void(OrderedJson&)>& edit) {
    OrderedJson j = good;
    edit(j);
    writeText(joints, j.dump());
  };
  writeJoints([](OrderedJson& j) { j["names"] = {"a", "b"}; });
  expectOpenError(joints, "24 SMPL joints, found 2");
  writeJoints([](OrderedJson& j) { j["names"][3] = j["names"][4]; });
  expectOpenError(joints, "distinct");
  writeJoints([](OrderedJson& j) { j["frames"].erase(1); });
  expectOpenError(joints, "must cover the whole sequence: first_frame 0 and 3 entries for 4 frames");
  writeJoints([](OrderedJson& j) { j["frames"].erase(1), j["first_frame"] = 1; });
  expectOpenError(joints, "must cover the whole sequence: first_frame 1 and 3 entries for 4 frames");
  writeJoints([](OrderedJson& j) { j["first_frame"] = 2; });
  expectOpenError(joints, "first_frame 2 and 4 entries go past the sequence's 4 frames");
  writeJoints([](OrderedJson& j) { j["first_frame"] = -1; });
  expectOpenError(joints, "\"first_frame\" must be an integer >= 0, got -1");
  writeJoints([](OrderedJson& j) { j["first_frame"] = 1.5; });
  expectOpenError(joints, "\"first_frame\" must be an integer >= 0, got 1.5");
  writeJoints([](OrderedJson& j) { j["first_frame"] = 0; });
  EXPECT_TRUE(RgbdSequence::open(dir_).groundTruth().joints);
  writeJoints([](OrderedJson& j) { j["frames"][2].erase(0); });
  expectOpenError(joints, "frames[2] must hold 24 joints");
  writeJoints([](OrderedJson& j) { j["frames"][3][23] = {0, 1}; });
  expectOpenError(joints, "frames[3][23] must be [x, y, z]");
  writeJoints([](OrderedJson& j) { j["frames"][1][5][2] = "x"; });
  expectOpenError(joints, "frames[1][5] must be [x, y, z] with three finite numbers");
  writeJoints([](OrderedJson& j) { j.erase("names"); });
  expectOpenError(joints, "missing field \"names\"");
  writeJoints([](OrderedJson&) {});
  EXPECT_TRUE(RgbdSequence::open(dir_).groundTruth().joints);

  fs::remove(p("gt/mesh/000002/upper.ply"));
  expectOpenError("gt/mesh/000002/upper.ply", "ground-truth mesh is missing");
  fs::remove_all(p("gt/mesh/000002"));
  expectOpenError("gt/mesh/000002", "frame is missing");
  fs::remove_all(p("gt/mesh"));
  fs::remove(p("gt/labels/000001.png"));
  expectOpenError("gt/labels/000001.png", "frame is missing");
}

TEST(JointTrackIO, PartOfASequenceRoundTripsAndOldFilesRead) {
  using test::readBytes;
  using test::writeBytes;
  test::TempDir dir;
  JointTrack t;
  for (int k = 0; k < 24; ++k) t.names.push_back("joint" + std::to_string(k));
  t.firstFrame = 5;
  for (int f = 0; f < 3; ++f) {
    std::array<Eigen::Vector3d, 24> row;
    for (int k = 0; k < 24; ++k) row[k] = Eigen::Vector3d(0.1 * f + 1e-3 * k, -0.7 / (k + 1), 1.0 / 3.0);
    t.frames.push_back(row);
  }
  writeBytes(dir / "joints.json", jointTrackText(t));
  const JointTrack r = readJointTrack(dir / "joints.json", 8);
  EXPECT_EQ(r.names, t.names);
  EXPECT_EQ(r.firstFrame, 5);
  ASSERT_EQ(r.frames.size(), 3u);
  for (int f = 0; f < 3; ++f)
    for (int k = 0; k < 24; ++k) EXPECT_EQ(r.frames[f][k], t.frames[f][k]) << f << " " << k;
  // Frames 5..7 of an 8-frame sequence fit; of a 7-frame one they do not.
  test::expectInputError([&] { readJointTrack(dir / "joints.json", 7); }, dir / "joints.json",
                   "first_frame 5 and 3 entries go past the sequence's 7 frames");
  // A file written before first_frame existed covers the sequence from frame 0.
  OrderedJson old = OrderedJson::parse(readBytes(dir / "joints.json"));
  old.erase("first_frame");
  writeBytes(dir / "old.json", old.dump());
  EXPECT_EQ(readJointTrack(dir / "old.json").firstFrame, 0);
}

// ---------------------------------------------------------------------------------------
// Image errors (readDepth / readColor / validateFull)

TEST_F(SequenceTest, TruncatedDepthPng) {
  writeSequence(false);
  const fs::path f = p("depth/000001.png");
  const auto size = fs::file_size(f);
  fs::resize_file(f, size / 2);
  expectValidateError("depth/000001.png", "truncated PNG");
}

TEST_F(SequenceTest, EightBitDepth) {
  writeSequence(false);
  cv::imwrite(p("depth/000002.png").string(), cv::Mat(kH, kW, CV_8UC1, cv::Scalar(100)));
  expectValidateError("depth/000002.png", "16-bit single-channel");
}

TEST_F(SequenceTest, ColourDepthSizeMismatch) {
  writeSequence(false);
  cv::imwrite(p("color/000001.png").string(),
              cv::Mat(kH / 2, kW / 2, CV_8UC3, cv::Scalar(1, 2, 3)));
  expectValidateError("color/000001.png", "colour/depth size mismatch");
}

TEST_F(SequenceTest, DepthSizeDiffersFromCamera) {
  writeSequence(false);
  cv::imwrite(p("depth/000003.png").string(), cv::Mat(kH, kW + 2, CV_16UC1, cv::Scalar(900)));
  expectValidateError("depth/000003.png", "depth is 66x48 but");
}

TEST_F(SequenceTest, AllZeroDepth) {
  writeSequence(false);
  cv::imwrite(p("depth/000000.png").string(), cv::Mat(kH, kW, CV_16UC1, cv::Scalar(0)));
  expectValidateError("depth/000000.png", "no valid depth pixel");
}

TEST_F(SequenceTest, LabelErrors) {
  writeSequence();
  cv::Mat l = labels(0);
  l.at<uint8_t>(7, 9) = 7;
  cv::imwrite(p("gt/labels/000002.png").string(), l);
  expectValidateError("gt/labels/000002.png", "label 7 at pixel (9, 7)");
  cv::imwrite(p("gt/labels/000002.png").string(), cv::Mat(kH, kW, CV_16UC1, cv::Scalar(1)));
  expectValidateError("gt/labels/000002.png", "8-bit single-channel");
  cv::imwrite(p("gt/labels/000002.png").string(), cv::Mat(kH, kW - 1, CV_8UC1, cv::Scalar(1)));
  expectValidateError("gt/labels/000002.png", "labels are 63x48");
}

TEST_F(SequenceTest, ReferenceColourSizeMismatch) {
  writeSequence();
  fs::create_directories(p("reference/back/color"));
  for (int i = 0; i < kFrames; ++i) {
    cv::imwrite(p("reference/back/color/" + frameFileName(i, ".png")).string(),
                i == 2 ? cv::Mat(10, 10, CV_8UC3) : color(i));
  }
  expectValidateError("reference/back/color/000002.png", "colour/depth size mismatch");
}

// ---------------------------------------------------------------------------------------
// Helpers, TUM parsing, previews

TEST(SequenceHelpers, EvenlySpacedFrames) {
  EXPECT_EQ(evenlySpacedFrames(10, 3), (std::vector<int>{0, 5, 9}));  // 4.5 rounds away from 0
  EXPECT_EQ(evenlySpacedFrames(3, 6), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(evenlySpacedFrames(100, 1), (std::vector<int>{0}));
  EXPECT_TRUE(evenlySpacedFrames(0, 4).empty());
}

TEST_F(SequenceTest, TumListAndAssociation) {
  writeText("rgb.txt",
            "# color images\n# timestamp filename\n2.0 rgb/2.png\n1.0 rgb/1.png\n3.5 rgb/3.png\n");
  writeText("depth.txt",
            "1.01 depth/1.png\n1.995 depth/2a.png\n2.012 depth/2b.png\n3.0 depth/3.png\n");
  const auto rgb = readTumList(p("rgb.txt"));
  ASSERT_EQ(rgb.size(), 3u);
  EXPECT_EQ(rgb[0].file, "rgb/1.png");  // sorted by time
  const auto frames = associateTum(rgb, readTumList(p("depth.txt")), kTumMaxDt);
  ASSERT_EQ(frames.size(), 2u);  // 3.5 has no depth within 0.02 s; 2.0 takes the nearer 1.995
  EXPECT_EQ(frames[0].depthFile, "depth/1.png");
  EXPECT_EQ(frames[1].depthFile, "depth/2a.png");
  EXPECT_EQ(frames[1].rgbFile, "rgb/2.png");

  writeText("bad.txt", "1.0 rgb/1.png extra\n");
  expectInputError([&] { readTumList(p("bad.txt")); }, "bad.txt", "line 1");
  writeText("bad.txt", "1.0x rgb/1.png\n");
  expectInputError([&] { readTumList(p("bad.txt")); }, "bad.txt", "not a timestamp");

  writeText("assoc.txt", "2.0 depth/b.png 2.01 rgb/b.png\n1.0 depth/a.png 1.01 rgb/a.png\n");
  const auto assoc = readTumAssociations(p("assoc.txt"));
  ASSERT_EQ(assoc.size(), 2u);
  EXPECT_EQ(assoc[0].depthFile, "depth/a.png");  // columns recognised by folder, sorted
  EXPECT_EQ(assoc[0].rgbTime, 1.01);

  EXPECT_EQ(tumPreset("fr1")->fx, 517.3);
  EXPECT_EQ(tumPreset("ros")->cy, 239.5);
  EXPECT_FALSE(tumPreset("fr4"));
}

TEST(Preview, DepthAndLabelColours) {
  cv::Mat d(1, 4, CV_32FC1);
  d.at<float>(0) = 0;
  d.at<float>(1) = 0.1f;  // below the range: clamped to the near colour
  d.at<float>(2) = 0.3f;
  d.at<float>(3) = std::numeric_limits<float>::quiet_NaN();
  const cv::Mat c = colorizeDepth(d);
  ASSERT_EQ(c.type(), CV_8UC3);
  EXPECT_EQ(c.at<cv::Vec3b>(0), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(c.at<cv::Vec3b>(3), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(c.at<cv::Vec3b>(1), c.at<cv::Vec3b>(2));
  EXPECT_NE(c.at<cv::Vec3b>(2), cv::Vec3b(0, 0, 0));

  cv::Mat l(1, 5, CV_8UC1);
  for (int v = 0; v < 5; ++v) l.at<uint8_t>(v) = static_cast<uint8_t>(v);
  const cv::Mat lc = colorizeLabels(l);
  for (int v = 0; v < 5; ++v) EXPECT_EQ(lc.at<cv::Vec3b>(v), labelColor(v));
  EXPECT_EQ(labelColor(9), cv::Vec3b(255, 0, 255));
}

TEST(Preview, ContactSheetLayout) {
  std::vector<SheetCell> cells = {{cv::Mat(48, 64, CV_8UC3, cv::Scalar(0, 255, 0)), "a"},
                                  {cv::Mat(), "missing"},
                                  {cv::Mat(480, 640, CV_8UC1, cv::Scalar(200)), "b"}};
  ContactSheetOptions o;
  o.columns = 2;
  o.title = "title";
  const cv::Mat sheet = composeContactSheet(cells, o);
  ASSERT_EQ(sheet.type(), CV_8UC3);
  EXPECT_EQ(sheet.cols, 2 * (o.thumbWidth + o.padding) + o.padding);
  EXPECT_GT(sheet.rows, 2 * o.thumbHeight);
  EXPECT_TRUE(equal(composeContactSheet(cells, o), sheet));  // deterministic
}

}  // namespace
}  // namespace simulcap
