// simulcap-body end to end: commands, export of a retargeted clip, bad inputs.

#include <cstring>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "CliTest.h"
#include "body/BodyModelIO.h"
#include "io/GlbIO.h"
#include "io/PlyIO.h"

namespace simulcap::test {
namespace {

using BodyCli = CliTest;

const std::string kCmu = SIMULCAP_CMU_DIR;

TEST_F(BodyCli, ListsCommandsAndRejectsUnknownOnes) {
  const RunResult help = run("body", {"--help"});
  EXPECT_EQ(help.code, 0);
  for (const char* c : {"make-default", "export", "convert-bvh", "fit-prior", "gallery"}) {
    EXPECT_NE(help.out.find(c), std::string::npos) << c;
  }
  const RunResult exportHelp = run("body", {"export", "--help"});
  EXPECT_EQ(exportHelp.code, 0);
  EXPECT_NE(exportHelp.out.find("usage: simulcap-body export"), std::string::npos);
  EXPECT_NE(exportHelp.out.find("--bvh CLIP.bvh"), std::string::npos);
  EXPECT_EQ(run("body", {"dance"}).code, 2);
  EXPECT_EQ(run("body", {}).code, 2);
}

TEST_F(BodyCli, ExportsARetargetedClipAsPlyAndAnimatedGlb) {
  const RunResult r = run("body", {"export", "--bvh", kCmu + "/02_01.bvh", "--frame", "20",
                                   "--shape", "1.0,-0.5", "--output", (tmp_ / "walk").string(),
                                   "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const TriMesh posed = readPly(tmp_ / "walk/body.ply");
  EXPECT_GT(posed.vertexCount(), 7000u);
  const GlbSkinnedScene glb = readGlbSkinned(tmp_ / "walk/body.glb");
  ASSERT_EQ(glb.meshes.size(), 1u);
  EXPECT_EQ(glb.meshes[0].mesh.vertexCount(), posed.vertexCount());
  EXPECT_TRUE(glb.meshes[0].isSkinned());
  EXPECT_EQ(glb.skin.jointNames.size(), 24u);
  ASSERT_EQ(glb.animations.size(), 1u);
  EXPECT_TRUE(fs::exists(tmp_ / "walk/preview.png"));
  EXPECT_TRUE(fs::exists(tmp_ / "walk/stage.json"));
}

TEST_F(BodyCli, GalleryDrawsEveryPictureOfTheBody) {
  const RunResult r = run("body", {"gallery", "--output", (tmp_ / "g").string(), "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::set<std::string> expected = {"stage.json", "garments.png", "mean_tpose.png",
                                    "mean_parts.png", "mean_apose.png", "mean_walk.png"};
  for (const char* c : {"height", "weight", "shoulder_width", "hip_width", "chest", "waist",
                        "arm_length", "leg_length", "torso_length", "head_size"}) {
    expected.insert(std::string(c) + "_plus2.png");
    expected.insert(std::string(c) + "_minus2.png");
  }
  for (const char* j : {"pelvis", "spine1", "spine2", "spine3", "left_collar", "left_shoulder",
                        "left_hip", "neck", "left_knee", "left_elbow"}) {
    expected.insert(std::string("weights_") + j + ".png");
  }
  for (const char* c : {"head", "hand", "crotch", "shoulder", "feet", "apose_front", "tpose_chest",
                        "apose_chest", "walk_hips"}) {
    expected.insert(std::string("closeup_") + c + ".png");
  }
  ASSERT_EQ(listing(tmp_ / "g"), expected);
  // Every picture shows something in each of its four views (background: 40, 40, 40),
  // and no two pictures are the same.
  std::set<std::string> digests;
  for (const std::string& name : expected) {
    if (name == "stage.json") continue;
    const cv::Mat img = cv::imread((tmp_ / "g" / name).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << name;
    EXPECT_GE(img.rows, 60) << name;
    const int views = 4, w = img.cols / views;
    for (int v = 0; v < views; ++v) {
      long shown = 0;
      for (int y = 0; y < img.rows; ++y)
        for (int x = v * w; x < (v + 1) * w; ++x) shown += img.at<cv::Vec3b>(y, x) != cv::Vec3b(40, 40, 40);
      const double share = static_cast<double>(shown) / (static_cast<double>(w) * img.rows);
      EXPECT_GT(share, 0.02) << name << " view " << v;
      EXPECT_LT(share, 0.95) << name << " view " << v;
    }
    EXPECT_TRUE(digests.insert(readAll(tmp_ / "g" / name)).second) << name << " repeats a picture";
  }
  // The garments picture: three rows (outfits) of four views, taller than wide per view.
  const cv::Mat garments = cv::imread((tmp_ / "g/garments.png").string());
  EXPECT_GT(garments.rows, 3 * (garments.cols / 4));
}

TEST_F(BodyCli, PosesKnowTheirBodyAndAnotherBodyIsRefused) {
  // convert-bvh records the rest joints of the body (at --shape) the poses move; export
  // with those poses on the body at another shape is bad input naming the poses file.
  const RunResult c = run("body", {"convert-bvh", kCmu + "/02_01.bvh", "--shape", "1.5",
                                   "--output", (tmp_ / "clip").string(), "--quiet"});
  ASSERT_EQ(c.code, 0) << c.err;
  const fs::path poses = tmp_ / "clip/poses.json";
  EXPECT_TRUE(readPoseSequence(poses).restJoints.has_value());
  EXPECT_BAD_INPUT(run("body", {"export", "--poses", poses.string(), "--output",
                                (tmp_ / "wrong").string()}),
                   "poses.json", "made for another body");
  EXPECT_FALSE(fs::exists(tmp_ / "wrong"));
  const RunResult ok = run("body", {"export", "--poses", poses.string(), "--shape", "1.5",
                                    "--output", (tmp_ / "right").string(), "--quiet"});
  EXPECT_EQ(ok.code, 0) << ok.err;
}

TEST_F(BodyCli, BadInputsExitTwoAndWriteNothing) {
  // A BVH whose MOTION block ends early.
  std::string bvh = readAll(kCmu + "/02_01.bvh");
  bvh.resize(bvh.size() * 2 / 3);
  writeAll(tmp_ / "cut.bvh", bvh);
  EXPECT_BAD_INPUT(run("body", {"convert-bvh", (tmp_ / "cut.bvh").string(), "--output",
                                (tmp_ / "a").string()}),
                   "cut.bvh", "");
  // A pose sequence with a frame of the wrong length.
  writeAll(tmp_ / "poses.json",
           R"({"fps": 30, "source": "hand", "joint_names": [], "frames": [[0, 0, 0]]})");
  const RunResult poses = run("body", {"export", "--poses", (tmp_ / "poses.json").string(),
                                       "--output", (tmp_ / "b").string()});
  EXPECT_EQ(poses.code, 2) << poses.err;
  EXPECT_NE(poses.err.find("poses.json"), std::string::npos) << poses.err;
  // Too many shape coefficients, a frame outside the clip, one clip for the prior.
  EXPECT_EQ(run("body", {"export", "--shape", "0,0,0,0,0,0,0,0,0,0,0", "--output",
                         (tmp_ / "c").string()}).code,
            2);
  EXPECT_EQ(run("body", {"export", "--bvh", kCmu + "/02_01.bvh", "--frame", "100000",
                         "--output", (tmp_ / "d").string()}).code,
            2);
  EXPECT_EQ(run("body", {"fit-prior", "--bvh", kCmu + "/02_01.bvh", "--output",
                         (tmp_ / "e").string()}).code,
            2);
  EXPECT_EQ(listing(tmp_), (std::set<std::string>{"cut.bvh", "poses.json"}));
}

/// @brief Sets float @p index of block @p block of a .body file (format: libcore/body/README.md:
/// 8-byte magic, uint64 header length, JSON header with block offsets, data).
void patchBodyFloat(const fs::path& file, const char* block, std::size_t index, float value) {
  std::string bytes = readAll(file);
  std::uint64_t length = 0;
  std::memcpy(&length, bytes.data() + 8, 8);
  const auto header = nlohmann::json::parse(bytes.substr(16, length));
  const std::size_t offset = 16 + length + header["blocks"][block]["offset"].get<std::size_t>();
  std::memcpy(bytes.data() + offset + index * sizeof(float), &value, sizeof(float));
  writeAll(file, bytes);
}

TEST_F(BodyCli, BodyFileWithBadWeightsIsRejectedWithThePlace) {
  ASSERT_EQ(run("body", {"make-default", "--output", (tmp_ / "default").string(), "--quiet"}).code, 0);
  fs::copy_file(tmp_ / "default/default.body", tmp_ / "bad.body");
  patchBodyFloat(tmp_ / "bad.body", "skin_weights", 4 * 12, 0.5f);  // vertex 12, first slot
  const RunResult r = run("body", {"export", "--body", (tmp_ / "bad.body").string(), "--output",
                                   (tmp_ / "out").string()});
  EXPECT_BAD_INPUT(r, "bad.body", "vertex 12: skin weights sum to");
  EXPECT_FALSE(fs::exists(tmp_ / "out"));
  EXPECT_FALSE(fs::exists(tmp_ / "out.partial"));
  // The untouched file exports.
  EXPECT_EQ(run("body", {"export", "--body", (tmp_ / "default/default.body").string(), "--output",
                         (tmp_ / "ok").string(), "--quiet"}).code,
            0);
}

}  // namespace
}  // namespace simulcap::test
