// simulcap-oracle and simulcap-eval for track-body on the shared tiny sequence: the oracle's
// artifact is the truth (MPJPE 0), a known displacement of its joints is measured exactly,
// and bad input exits 2 naming the file.
#include <gtest/gtest.h>

#include <fstream>

#include "TinySequenceCliTest.h"
#include "base/Json.h"
#include "io/JointTrack.h"
#include "io/RgbdSequence.h"

namespace simulcap::test {
namespace {

class EvalOracleCli : public TinySequenceCliTest {};

TEST_F(EvalOracleCli, TheOracleIsTheTruthAndAShiftIsMeasuredExactly) {
  ASSERT_EQ(run("oracle", {"track-body", seq_.string(), "--frames", "performance", "--output",
                           (tmp_ / "run/track-body").string(), "--quiet"}).code, 0);
  const RunResult e = run("eval", {"track-body", (tmp_ / "run").string(), seq_.string(), "--quiet"});
  ASSERT_EQ(e.code, 0) << e.err;
  OrderedJson report = readJsonFile(tmp_ / "run/eval/track-body/report.json");
  const RgbdSequence seq = RgbdSequence::open(seq_);
  EXPECT_EQ(report["first_frame"].get<int>(), seq.performance()->first);
  EXPECT_EQ(report["mpjpe_mm"]["frames"].get<int>(), seq.performance()->size());
  EXPECT_LT(report["mpjpe_mm"]["max"].get<double>(), 1e-6);
  EXPECT_EQ(report["lost_frames"].get<int>(), 0);
  EXPECT_LT(report["front_share"]["mean"].get<double>(), 0.02);  // the true body, under the clothes

  // Every joint 3 cm to the side and 4 cm down: MPJPE exactly 50 mm, PA-MPJPE 0 (a
  // translation), nothing lost.
  JointTrack joints = readJointTrack(tmp_ / "run/track-body/joints.json", seq.frameCount());
  for (auto& f : joints.frames)
    for (auto& p : f) p += Eigen::Vector3d(0.03, 0.04, 0.0);
  fs::create_directories(tmp_ / "moved");
  fs::copy(tmp_ / "run/track-body", tmp_ / "moved/track-body");
  std::ofstream(tmp_ / "moved/track-body/joints.json") << jointTrackText(joints);
  ASSERT_EQ(run("eval", {"track-body", (tmp_ / "moved").string(), seq_.string(), "--quiet"}).code, 0);
  report = readJsonFile(tmp_ / "moved/eval/track-body/report.json");
  EXPECT_NEAR(report["mpjpe_mm"]["mean"].get<double>(), 50.0, 1e-6);
  EXPECT_NEAR(report["mpjpe_mm"]["max"].get<double>(), 50.0, 1e-6);
  EXPECT_LT(report["pa_mpjpe_mm"]["max"].get<double>(), 1e-6);
  EXPECT_EQ(report["lost_frames"].get<int>(), 0);
}

TEST_F(EvalOracleCli, BadInputExitsTwoNamingTheFile) {
  EXPECT_BAD_INPUT(run("eval", {"track-body", (tmp_ / "empty").string(), seq_.string()}),
                   "poses.json", "missing");
  ASSERT_EQ(run("testscene", {"--output", (tmp_ / "spheres").string(), "--quiet"}).code, 0);
  EXPECT_BAD_INPUT(run("oracle", {"track-body", (tmp_ / "spheres").string(), "--output",
                                  (tmp_ / "o").string()}),
                   "model.body", "");
  EXPECT_FALSE(fs::exists(tmp_ / "o"));
}

}  // namespace
}  // namespace simulcap::test
