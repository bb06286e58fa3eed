// simulcap-track-body end to end on the shared tiny sequence's turn-around: the artifact's
// files and formats, the first frames against gt/joints.json (a test may read gt/; the
// stage never does), and bad input (exit 2 naming the file, nothing written).
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "TinySequenceCliTest.h"
#include "base/Files.h"
#include "base/Json.h"
#include "body/BodyModelIO.h"
#include "io/JointTrack.h"
#include "io/RgbdSequence.h"
#include "scene/WorldFrame.h"

namespace simulcap::test {
namespace {

class TrackBodyCli : public TinySequenceCliTest {};

TEST_F(TrackBodyCli, WritesPosesJointsFloorFramesAndPreviews) {
  // The wide search off for time: the tiny sequence turns 16 degrees a frame and loses
  // the track at its side views, where every failed frame would run 5 more fits.
  const RunResult r = run("track-body", {seq_.string(), "--body", (seq_ / "gt/body/model.body").string(),
                                         "--frames", "turnaround", "--set", "track.recovery_search_yaws_deg=[]",
                                         "--output", (tmp_ / "tb").string(), "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const RgbdSequence seq = RgbdSequence::open(seq_);
  const FrameRange range = *seq.turnaround();
  std::set<std::string> expected = {"body.body", "floor.json", "frames.csv", "joints.json",
                                    "poses.json", "stage.json"};
  for (int i : evenlySpacedFrames(range.size(), 4)) expected.insert("preview_" + frameFileName(range.first + i, ".png"));
  EXPECT_EQ(listing(tmp_ / "tb"), expected);

  const PoseSequence poses = readPoseSequence(tmp_ / "tb/poses.json");
  EXPECT_EQ(poses.firstFrame, range.first);
  EXPECT_EQ(static_cast<int>(poses.frames.size()), range.size());
  const BodyModel body = readBodyModel(tmp_ / "tb/body.body");
  EXPECT_NO_THROW(requirePosesMatchBody(poses, bodyRestJoints(body), tmp_ / "tb/poses.json", "body.body"));
  const JointTrack joints = readJointTrack(tmp_ / "tb/joints.json", seq.frameCount());
  ASSERT_EQ(static_cast<int>(joints.frames.size()), range.size());
  EXPECT_NO_THROW(readWorldFrame(tmp_ / "tb/floor.json"));
  // The parameters actually used are saved beside the results.
  const OrderedJson stage = readJsonFile(tmp_ / "tb/stage.json");
  EXPECT_EQ(stage["config"]["track"]["icp_iterations"].get<int>(), 6);
  EXPECT_TRUE(stage["config"].contains("person") && stage["config"].contains("floor"));
  std::ifstream csv(tmp_ / "tb/frames.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, range.size() + 1);
  // The first frames, before the turn reaches the side view, against the ground truth
  // (the ground-truth body, so only the clothes separate data and body: measured 20-26 mm).
  for (int i = 0; i < 5; ++i) {
    double sum = 0;
    for (int k = 0; k < 24; ++k) sum += (joints.frames[i][k] - seq.gtJoints()[range.first + i][k]).norm();
    EXPECT_LT(sum / 24, 0.04) << "frame " << range.first + i;
  }
}

TEST_F(TrackBodyCli, AKilledRunResumesToTheSameFiles) {
  // Checkpoints every 3 frames; killed after its second file (a preview, a third of the
  // way), then run again: the same files as the uninterrupted run, frames.csv but its
  // milliseconds column. The embedded default body: its shape, fitted on the first frame,
  // comes back from the checkpoint (skinned at the mean shape, the resumed frames differ).
  auto args = [&](const std::string& dir) {
    return std::vector<std::string>{seq_.string(),
                                    "--frames", "turnaround", "--set", "track.checkpoint_every=3",
                                    "--set", "track.recovery_search_yaws_deg=[]",  // for time
                                    "--output", (tmp_ / dir).string(), "--quiet"};
  };
  ASSERT_EQ(run("track-body", args("a")).code, 0);
  const RunResult killed = run("track-body", args("b"), "SIMULCAP_ABORT_AFTER_WRITES=2");
  EXPECT_NE(killed.code, 0);
  ASSERT_TRUE(fs::is_regular_file(tmp_ / "b.partial/.checkpoint/track.json"));
  const RunResult resumed = run("track-body", args("b"));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(readAll(tmp_ / "b/stage.json").find("\"resumed\": true"), std::string::npos);
  const std::set<std::string> files = listing(tmp_ / "a");
  EXPECT_EQ(listing(tmp_ / "b"), files);
  auto withoutMs = [](const std::string& csv) {  // every line up to its last comma
    std::string out;
    std::istringstream in(csv);
    for (std::string line; std::getline(in, line);) out += line.substr(0, line.rfind(',')) + "\n";
    return out;
  };
  // body.body is the default body at the fitted shape, and the poses move it.
  const BodyModel body = readBodyModel(tmp_ / "b/body.body");
  EXPECT_TRUE(body.shapeDirs.isZero(0.0f));
  EXPECT_NO_THROW(requirePosesMatchBody(readPoseSequence(tmp_ / "b/poses.json"), bodyRestJoints(body),
                                        tmp_ / "b/poses.json", "body.body"));
  for (const std::string& f : files) {
    if (f == "stage.json") continue;
    if (f == "frames.csv") {
      EXPECT_EQ(withoutMs(readAll(tmp_ / "a" / f)), withoutMs(readAll(tmp_ / "b" / f)));
    } else {
      EXPECT_TRUE(readAll(tmp_ / "a" / f) == readAll(tmp_ / "b" / f)) << f;
    }
  }
}

TEST_F(TrackBodyCli, BadInputExitsTwoNamingTheFileAndWritesNothing) {
  EXPECT_BAD_INPUT(run("track-body", {seq_.string(), "--body", (tmp_ / "missing.body").string(),
                                      "--output", (tmp_ / "a").string()}),
                   "missing.body", "");
  std::ofstream(tmp_ / "floor.json") << "{\"format\": \"simulcap-floor\", \"version\": 1}";
  EXPECT_BAD_INPUT(run("track-body", {seq_.string(), "--floor", (tmp_ / "floor.json").string(),
                                      "--output", (tmp_ / "b").string()}),
                   "floor.json", "normal");
  EXPECT_EQ(run("track-body", {seq_.string(), "--frames", "middle", "--output", (tmp_ / "c").string()}).code, 2);
  // No floor, no person: the thresholds set beyond what the frame holds.
  EXPECT_BAD_INPUT(run("track-body", {seq_.string(), "--set", "floor.min_inliers=100000000",
                                      "--output", (tmp_ / "d").string()}),
                   "000000.png", "no floor");
  EXPECT_BAD_INPUT(run("track-body", {seq_.string(), "--set", "person.min_pixels=100000000",
                                      "--output", (tmp_ / "e").string()}),
                   "000000.png", "no person");
  EXPECT_EQ(listing(tmp_), (std::set<std::string>{"floor.json"}));
}

}  // namespace
}  // namespace simulcap::test
