// simulcap-body end to end: commands, export of a retargeted clip, bad inputs.

#include <cstring>
#include <nlohmann/json.hpp>

#include "CliTest.h"
#include "io/GlbIO.h"
#include "io/PlyIO.h"

namespace simulcap::test {
namespace {

using BodyCli = CliTest;

const std::string kCmu = SIMULCAP_CMU_DIR;

TEST_F(BodyCli, ListsCommandsAndRejectsUnknownOnes) {
  const RunResult help = run("body", {"--help"});
  EXPECT_EQ(help.code, 0);
  for (const char* c : {"make-default", "export", "convert-bvh", "fit-prior"}) {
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
