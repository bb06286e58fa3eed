// simulcap-parse, and its simulcap-eval / simulcap-oracle commands, on the shared tiny
// sequence: the artifact's files, its labels against gt/labels, the oracle as the truth,
// identical labels for any thread count and after a kill, and bad input.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "TinySequenceCliTest.h"
#include "base/Files.h"
#include "base/Json.h"
#include "io/RgbdSequence.h"

namespace simulcap::test {
namespace {

class ParseCli : public TinySequenceCliTest {};

TEST_F(ParseCli, LabelsEveryFrameLikeTheGroundTruth) {
  const RunResult r = run("parse", {seq_.string(), "--output", (tmp_ / "run/parse").string(), "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const RgbdSequence seq = RgbdSequence::open(seq_);
  for (const char* f : {"colors.json", "floor.json", "report.json", "prior.png", "sheet.png", "stage.json"}) {
    EXPECT_TRUE(fs::is_regular_file(tmp_ / "run/parse" / f)) << f;
  }
  EXPECT_EQ(static_cast<int>(listing(tmp_ / "run/parse/labels").size()), seq.frameCount());
  const OrderedJson colors = readJsonFile(tmp_ / "run/parse/colors.json");
  for (const char* l : {"upper", "lower", "skin"}) EXPECT_FALSE(colors["labels"][l]["clusters"].empty()) << l;
  const OrderedJson report = readJsonFile(tmp_ / "run/parse/report.json");
  EXPECT_EQ(static_cast<int>(report["per_frame"].size()), seq.frameCount());
  EXPECT_GT(report["classify_frames_per_s"].get<double>(), 0.0);

  const RunResult e = run("eval", {"parse", (tmp_ / "run").string(), seq_.string(), "--quiet"});
  ASSERT_EQ(e.code, 0) << e.err;
  const OrderedJson ev = readJsonFile(tmp_ / "run/eval/parse/report.json");
  // Measured on this fixture: see libcore/parse/README.md; the Done-when's figures are the
  // default sequences'.
  EXPECT_GT(ev["iou"]["upper"]["mean"].get<double>(), 0.9);
  EXPECT_GT(ev["iou"]["lower"]["mean"].get<double>(), 0.9);
  EXPECT_GT(ev["iou"]["skin"]["mean"].get<double>(), 0.8);
  EXPECT_GT(ev["person_iou"]["mean"].get<double>(), 0.93);

  // The oracle is the truth.
  ASSERT_EQ(run("oracle", {"parse", seq_.string(), "--output", (tmp_ / "truth/parse").string(), "--quiet"}).code, 0);
  ASSERT_EQ(run("eval", {"parse", (tmp_ / "truth").string(), seq_.string(), "--quiet"}).code, 0);
  const OrderedJson tv = readJsonFile(tmp_ / "truth/eval/parse/report.json");
  for (const char* l : {"upper", "lower", "skin"}) EXPECT_DOUBLE_EQ(tv["iou"][l]["min"].get<double>(), 1.0) << l;
  EXPECT_DOUBLE_EQ(tv["person_iou"]["min"].get<double>(), 1.0);
}

TEST_F(ParseCli, TheSameLabelsForAnyThreadCountAndAfterAKill) {
  auto args = [&](const std::string& dir, const std::string& threads) {
    return std::vector<std::string>{seq_.string(), "--threads", threads, "--output", (tmp_ / dir).string(), "--quiet"};
  };
  ASSERT_EQ(run("parse", args("a", "1")).code, 0);
  ASSERT_EQ(run("parse", args("b", "2")).code, 0);
  EXPECT_NE(run("parse", args("c", "2"), "SIMULCAP_ABORT_AFTER_WRITES=20").code, 0);
  ASSERT_TRUE(fs::is_directory(tmp_ / "c.partial/labels"));
  ASSERT_EQ(run("parse", args("c", "2")).code, 0);
  const std::set<std::string> labels = listing(tmp_ / "a/labels");
  EXPECT_EQ(listing(tmp_ / "b/labels"), labels);
  EXPECT_EQ(listing(tmp_ / "c/labels"), labels);
  for (const std::string& f : labels) {
    EXPECT_TRUE(readAll(tmp_ / "a/labels" / f) == readAll(tmp_ / "b/labels" / f)) << f;
    EXPECT_TRUE(readAll(tmp_ / "a/labels" / f) == readAll(tmp_ / "c/labels" / f)) << f;
  }
  EXPECT_EQ(readAll(tmp_ / "a/colors.json"), readAll(tmp_ / "c/colors.json"));
}

TEST_F(ParseCli, BadInputExitsTwoNamingTheFileAndWritesNothing) {
  // One colour everywhere: the garments cannot be told apart.
  fs::copy(seq_, tmp_ / "grey", fs::copy_options::recursive);
  const RgbdSequence seq = RgbdSequence::open(tmp_ / "grey");
  const int first = seq.turnaround() ? seq.turnaround()->first : 0;
  const fs::path color = seq.main().colorPath(first);
  cv::imwrite(color.string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90)));
  EXPECT_BAD_INPUT(run("parse", {(tmp_ / "grey").string(), "--output", (tmp_ / "o").string()}),
                   color.filename().string(), "colour");
  EXPECT_FALSE(fs::exists(tmp_ / "o"));
  EXPECT_FALSE(fs::exists(tmp_ / "o.partial"));
  // No person: three spheres on a floor.
  ASSERT_EQ(run("testscene", {"--output", (tmp_ / "spheres").string(), "--quiet"}).code, 0);
  EXPECT_BAD_INPUT(run("parse", {(tmp_ / "spheres").string(), "--output", (tmp_ / "o").string()}),
                   "depth", "no person");
  EXPECT_FALSE(fs::exists(tmp_ / "o"));
  // A later frame's colour unreadable: named, and no artifact.
  fs::copy(seq_, tmp_ / "broken", fs::copy_options::recursive);
  const fs::path late = RgbdSequence::open(tmp_ / "broken").main().colorPath(seq.frameCount() - 2);
  std::ofstream(late, std::ios::trunc) << "not a png";
  EXPECT_BAD_INPUT(run("parse", {(tmp_ / "broken").string(), "--output", (tmp_ / "o").string()}),
                   late.filename().string(), "");
  EXPECT_FALSE(fs::exists(tmp_ / "o"));
  EXPECT_BAD_INPUT(run("parse", {(tmp_ / "missing").string(), "--output", (tmp_ / "o").string()}), "missing", "");
  EXPECT_BAD_INPUT(run("parse", {seq_.string(), "--set", "parse.no_such_key=1", "--output", (tmp_ / "o").string()}),
                   "parse.no_such_key", "");
  EXPECT_BAD_INPUT(run("eval", {"parse", (tmp_ / "empty").string(), seq_.string()}), "labels", "missing");
  EXPECT_FALSE(fs::exists(tmp_ / "o"));
}

}  // namespace
}  // namespace simulcap::test
