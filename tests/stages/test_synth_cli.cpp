// simulcap-synth end to end: determinism, resuming and bad inputs on very short sequences
// (the tiny preset against its own ground truth: test_synth_tiny.cpp).

#include <nlohmann/json.hpp>

#include <Eigen/LU>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "CliTest.h"
#include "cloth/ClothModel.h"
#include "garment/Garment.h"
#include "eval/PointToMesh.h"
#include "io/PlyIO.h"
#include "io/RgbdSequence.h"
#include "render/Rasterizer.h"

namespace simulcap::test {
namespace {

const std::string kCmu = SIMULCAP_CMU_DIR;

using SynthCli = CliTest;

// 13 frames (7 turn-around, 3 blend, 3 performance) at 160 x 120 with 4 cm cloth: enough
// for checkpoints every 2 frames and a kill half-way, in seconds (the files, not their
// realism, are what these tests check).
const std::vector<std::string> kShort = {
    "--preset", "tiny", "--set", "synth.turnaround_s=0.2", "--set", "synth.performance_s=0.1",
    "--set", "synth.blend_s=0.1", "--set", "synth.checkpoint_every=2", "--set",
    "synth.gt_cloth.edge_m=0.04", "--set", "synth.camera.width=160", "--set",
    "synth.camera.height=120", "--set", "synth.camera.fx=131.25", "--set",
    "synth.camera.fy=131.25", "--set", "synth.camera.cx=79.5", "--set", "synth.camera.cy=59.5",
    "--quiet"};

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

/// Every file under @p dir but stage.json (whose timing differs), with its bytes.
std::map<std::string, std::string> contents(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || e.path().filename() == "stage.json") continue;
    out[fs::relative(e.path(), dir).string()] = readAll(e.path());
  }
  return out;
}

TEST_F(SynthCli, SameSeedSameFilesAndAnInterruptedRunResumesToThem) {
  const RunResult a = run("synth", with(kShort, {"--output", (tmp_ / "a").string(), "--seed", "5"}));
  ASSERT_EQ(a.code, 0) << a.err;
  const auto ca = contents(tmp_ / "a");
  EXPECT_GT(ca.size(), 50u);
  // Killed after 60 files (mid-sequence, after a checkpoint), then run again: the same
  // files as the uninterrupted run of another process with the same seed (so this shows
  // both the determinism of a seed and the resume).
  const RunResult killed = run("synth", with(kShort, {"--output", (tmp_ / "c").string(), "--seed", "5"}),
                               "SIMULCAP_ABORT_AFTER_WRITES=60");
  EXPECT_NE(killed.code, 0);
  EXPECT_FALSE(fs::exists(tmp_ / "c"));
  EXPECT_TRUE(fs::is_directory(tmp_ / "c.partial"));
  const RunResult resumed = run("synth", with(kShort, {"--output", (tmp_ / "c").string(), "--seed", "5"}));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(readAll(tmp_ / "c/stage.json").find("\"resumed\": true"), std::string::npos);
  EXPECT_TRUE(ca == contents(tmp_ / "c"));
  const RunResult other = run("synth", with(kShort, {"--output", (tmp_ / "d").string(), "--seed", "6"}));
  ASSERT_EQ(other.code, 0) << other.err;
  EXPECT_FALSE(ca == contents(tmp_ / "d"));
}

TEST_F(SynthCli, BadInputsExitTwoAndLeaveNothingBehind) {
  const std::string out = (tmp_ / "seq").string();
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  writeAll(tmp_ / "broken.bvh", "HIERARCHY\nROOT Hips\n{\n");
  const std::vector<Case> cases = {
      {{"--preset", "huge"}, "unknown preset \"huge\""},
      {{"--preset", "tiny", "--motion", (tmp_ / "missing.bvh").string()}, "missing.bvh"},
      {{"--preset", "tiny", "--motion", (tmp_ / "broken.bvh").string()}, "broken.bvh"},
      {{"--preset", "tiny", "--motion", kCmu + "/02_01.bvh", "--set", "synth.performance_s=600"},
       "clip too short"},
      {{"--preset", "tiny", "--set", "synth.upper=poncho"}, "unknown upper garment \"poncho\""},
      {{"--preset", "tiny", "--set", "synth.camera.distance_m=0.4"}, "does not see the subject"},
      {{"--preset", "tiny", "--body", (tmp_ / "none.body").string()}, "none.body"},
  };
  for (const Case& c : cases) {
    const RunResult r = run("synth", with(with(c.args, {"--output", out, "--quiet"}), {}));
    EXPECT_EQ(r.code, 2) << c.message << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(out + ".partial"));
  }
}

}  // namespace
}  // namespace simulcap::test
