// End-to-end checks of the stage framework on real executables: --help everywhere,
// resume after a kill, determinism in the seed, config errors, the Make pipeline.

#include <nlohmann/json.hpp>

#include "CliTest.h"

namespace simulcap::test {
namespace {

const std::vector<std::string> kSmallScene = {"--frames", "6",  "--width", "64",
                                              "--height", "48", "--quiet"};

std::vector<std::string> sceneArgs(const fs::path& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> a = kSmallScene;
  a.push_back("--output");
  a.push_back(out.string());
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

/// @brief stage.json without its "timing" section (the only part that may differ).
nlohmann::json manifestWithoutTiming(const fs::path& file) {
  nlohmann::json j = nlohmann::json::parse(readAll(file));
  j.erase("timing");
  return j;
}

void expectSameArtifacts(const fs::path& a, const fs::path& b) {
  const auto la = CliTest::listing(a), lb = CliTest::listing(b);
  EXPECT_EQ(la, lb);
  for (const auto& rel : la) {
    if (fs::is_directory(a / rel)) continue;
    if (rel == "stage.json") {
      nlohmann::json ja = manifestWithoutTiming(a / rel), jb = manifestWithoutTiming(b / rel);
      ja.erase("inputs");  // no inputs here, but keep the comparison about content
      jb.erase("inputs");
      EXPECT_EQ(ja, jb);
    } else {
      EXPECT_EQ(readAll(a / rel), readAll(b / rel)) << rel << " differs";
    }
  }
}

using StageFramework = CliTest;

TEST_F(StageFramework, EveryExecutableAnswersHelp) {
  int count = 0;
  for (const auto& e : fs::directory_iterator(SIMULCAP_BIN_DIR)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("simulcap-", 0) != 0) continue;
    const RunResult r = run(name.substr(9), {"--help"});
    EXPECT_EQ(r.code, 0) << name << ": " << r.err;
    EXPECT_NE(r.out.find("usage: " + name), std::string::npos) << name;
    EXPECT_NE(r.out.find("--threads"), std::string::npos) << name;
    ++count;
  }
  EXPECT_GE(count, 3);
}

TEST_F(StageFramework, KilledRunResumesToIdenticalResult) {
  const RunResult whole = run("testscene", sceneArgs(tmp_ / "whole"));
  ASSERT_EQ(whole.code, 0) << whole.err;

  // Abort abruptly after 7 files (mid-way through the frames), as a kill would.
  const RunResult killed =
      run("testscene", sceneArgs(tmp_ / "resumed"), "SIMULCAP_ABORT_AFTER_WRITES=7");
  EXPECT_EQ(killed.code, 137) << killed.err;
  EXPECT_FALSE(fs::exists(tmp_ / "resumed"));
  ASSERT_TRUE(fs::is_directory(tmp_ / "resumed.partial"));

  const RunResult resumed = run("testscene", sceneArgs(tmp_ / "resumed", {"--verbose"}));
  ASSERT_EQ(resumed.code, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("resuming"), std::string::npos) << resumed.err;
  EXPECT_FALSE(fs::exists(tmp_ / "resumed.partial"));
  expectSameArtifacts(tmp_ / "whole", tmp_ / "resumed");
}

TEST_F(StageFramework, SameSeedSameBytesOtherSeedOtherNoise) {
  ASSERT_EQ(run("testscene", sceneArgs(tmp_ / "a", {"--seed", "3"})).code, 0);
  ASSERT_EQ(run("testscene", sceneArgs(tmp_ / "b", {"--seed", "3"})).code, 0);
  ASSERT_EQ(run("testscene", sceneArgs(tmp_ / "c", {"--seed", "4"})).code, 0);
  expectSameArtifacts(tmp_ / "a", tmp_ / "b");
  EXPECT_NE(readAll(tmp_ / "a/depth/000002.png"), readAll(tmp_ / "c/depth/000002.png"));
  EXPECT_EQ(readAll(tmp_ / "a/color/000002.png"), readAll(tmp_ / "c/color/000002.png"));
}

TEST_F(StageFramework, ChangedOptionsDiscardStalePartial) {
  run("testscene", sceneArgs(tmp_ / "out", {"--seed", "1"}), "SIMULCAP_ABORT_AFTER_WRITES=5");
  ASSERT_TRUE(fs::exists(tmp_ / "out.partial"));
  const RunResult r = run("testscene", sceneArgs(tmp_ / "out", {"--seed", "2"}));
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_EQ(run("testscene", sceneArgs(tmp_ / "fresh", {"--seed", "2"})).code, 0);
  expectSameArtifacts(tmp_ / "fresh", tmp_ / "out");
}

TEST_F(StageFramework, UnknownConfigKeysAreRejectedBeforeWriting) {
  const RunResult bySet = run("testscene", sceneArgs(tmp_ / "out", {"--set", "depth.nope=1"}));
  EXPECT_BAD_INPUT(bySet, "--set depth.nope", "unknown config key \"depth.nope\"");

  writeAll(tmp_ / "overlay.jsonc",
           "// typo\n{ \"depth\": { \"max_m\": 3.0, \"bilateral_sigma\": 1 } }\n");
  const RunResult byFile =
      run("testscene", sceneArgs(tmp_ / "out", {"--config", (tmp_ / "overlay.jsonc").string()}));
  EXPECT_BAD_INPUT(byFile, "overlay.jsonc", "depth.bilateral_sigma");

  writeAll(tmp_ / "wrongtype.jsonc", "{ \"depth\": { \"max_m\": \"far\" } }");
  const RunResult byType =
      run("testscene", sceneArgs(tmp_ / "out", {"--config", (tmp_ / "wrongtype.jsonc").string()}));
  EXPECT_BAD_INPUT(byType, "wrongtype.jsonc", "must be a number");

  const RunResult missing =
      run("testscene", sceneArgs(tmp_ / "out", {"--config", (tmp_ / "absent.jsonc").string()}));
  EXPECT_BAD_INPUT(missing, "absent.jsonc", "missing");

  EXPECT_EQ(listing(tmp_), (std::set<std::string>{"overlay.jsonc", "wrongtype.jsonc"}));
}

TEST_F(StageFramework, OutputPathThatIsAFileIsUntouched) {
  writeAll(tmp_ / "precious.txt", "keep me");
  const RunResult r = run("testscene", sceneArgs(tmp_ / "precious.txt"));
  EXPECT_BAD_INPUT(r, "precious.txt", "output path is a file");
  EXPECT_EQ(readAll(tmp_ / "precious.txt"), "keep me");
  EXPECT_EQ(listing(tmp_), (std::set<std::string>{"precious.txt"}));
}

TEST_F(StageFramework, BadUsageExitsTwo) {
  EXPECT_EQ(run("testscene", {"--frames"}).code, 2);
  EXPECT_EQ(run("testscene", {"--output", (tmp_ / "o").string(), "--bogus"}).code, 2);
  EXPECT_EQ(run("testscene", sceneArgs(tmp_ / "o", {"--frames", "0"})).code, 2);
  EXPECT_EQ(run("testscene", sceneArgs(tmp_ / "o", {"--threads", "x"})).code, 2);
  EXPECT_FALSE(fs::exists(tmp_ / "o"));
  EXPECT_FALSE(fs::exists(tmp_ / "o.partial"));
}

TEST_F(StageFramework, MakePipelineRunsOnlyWhatIsStale) {
  ASSERT_EQ(run("testscene", sceneArgs(tmp_ / "seq")).code, 0);
  const std::string make = "make --no-print-directory -f '" + std::string(SIMULCAP_SOURCE_DIR) +
                           "/pipelines/simulcap.mk' SEQ='" + (tmp_ / "seq").string() + "' RUN='" +
                           (tmp_ / "run").string() + "' BIN='" + SIMULCAP_BIN_DIR + "' 2>&1";
  auto sh = [](const std::string& cmd, std::string& out) {
    out.clear();
    FILE* p = ::popen(cmd.c_str(), "r");
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
    const int status = ::pclose(p);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  std::string out;
  ASSERT_EQ(sh(make, out), 0) << out;
  EXPECT_NE(out.find("simulcap-inspect"), std::string::npos) << out;
  EXPECT_NE(readAll(tmp_ / "run/inspect/summary.txt").find("6"), std::string::npos);
  EXPECT_TRUE(fs::exists(tmp_ / "run/inspect/sheet.png"));

  ASSERT_EQ(sh(make, out), 0) << out;
  EXPECT_EQ(out.find("simulcap-inspect"), std::string::npos) << "re-ran although nothing changed:\n"
                                                             << out;

  ASSERT_EQ(sh(make + " SET=depth.max_m=3.5", out), 0) << out;  // other flags: stale
  EXPECT_NE(out.find("simulcap-inspect"), std::string::npos) << out;
}

}  // namespace
}  // namespace simulcap::test
