#include <gtest/gtest.h>

#include "TempDir.h"
#include "base/Error.h"
#include "base/Files.h"
#include "base/Json.h"
#include "stage/StageOutput.h"

namespace simulcap {
namespace {

StageOutput::Identity identity(int seed = 1) {
  StageOutput::Identity id;
  id.stage = "demo";
  id.version = "0";
  id.inputs = {{"seq", "/data/seq"}};
  id.options = OrderedJson::object();
  id.config = {{"depth", {{"max_m", 4.0}}}};
  id.seed = seed;
  return id;
}

TEST(StageOutput, CommitRenamesPartialAndWritesManifest) {
  test::TempDir tmp;
  const fs::path dir = tmp / "run/fuse";
  {
    StageOutput out(dir, identity(), {});
    EXPECT_TRUE(fs::is_directory(tmp / "run/fuse.partial"));
    out.writeText("frames/000000.txt", "a");
    out.addStepTime("load", 0.5);
    EXPECT_TRUE(out.has("frames/000000.txt"));
    EXPECT_FALSE(fs::exists(dir));
    out.commit(2);
  }
  EXPECT_FALSE(fs::exists(tmp / "run/fuse.partial"));
  EXPECT_EQ(readTextFile(dir / "frames/000000.txt"), "a");
  const OrderedJson m = readJsonFile(dir / "stage.json");
  EXPECT_EQ(m["stage"], "demo");
  EXPECT_EQ(m["seed"], 1);
  EXPECT_EQ(m["config"]["depth"]["max_m"], 4.0);
  EXPECT_EQ(m["timing"]["threads"], 2);
  EXPECT_DOUBLE_EQ(m["timing"]["steps_s"]["load"].get<double>(), 0.5);
  EXPECT_FALSE(fs::exists(dir / ".resume.json"));
}

TEST(StageOutput, ResumesOnlyTheSameRun) {
  test::TempDir tmp;
  const fs::path dir = tmp / "out";
  { StageOutput(dir, identity(1), {}).writeText("a.txt", "x"); }  // killed before commit
  {
    StageOutput again(dir, identity(1), {});
    EXPECT_TRUE(again.resumed());
    EXPECT_TRUE(again.has("a.txt"));
  }
  {
    StageOutput other(dir, identity(2), {});  // another seed: stale partial is discarded
    EXPECT_FALSE(other.resumed());
    EXPECT_FALSE(other.has("a.txt"));
  }
}

TEST(StageOutput, CheckpointsSurviveAKillAndVanishOnCommit) {
  test::TempDir tmp;
  const fs::path dir = tmp / "track";
  {
    StageOutput out(dir, identity(), {});
    writeTextAtomic(out.checkpointDir() / "state.json", "{\"next_frame\": 3}");
    out.writeText("frames/000002.txt", "pose");
  }  // killed: no commit
  StageOutput again(dir, identity(), {});
  ASSERT_TRUE(again.resumed());
  EXPECT_EQ(readTextFile(again.checkpointDir() / "state.json"), "{\"next_frame\": 3}");
  again.commit(1);
  EXPECT_FALSE(fs::exists(dir / ".checkpoint"));
  EXPECT_TRUE(fs::exists(dir / "frames/000002.txt"));
}

TEST(StageOutput, ReplacesPreviousArtifact) {
  test::TempDir tmp;
  const fs::path dir = tmp / "out";
  {
    StageOutput a(dir, identity(), {});
    a.writeText("old.txt", "old");
    a.commit(1);
  }
  {
    StageOutput b(dir, identity(), {});
    b.writeText("new.txt", "new");
    b.commit(1);
  }
  EXPECT_TRUE(fs::exists(dir / "new.txt"));
  EXPECT_FALSE(fs::exists(dir / "old.txt"));
  EXPECT_FALSE(fs::exists(tmp / "out.partial"));
}

TEST(StageOutput, RejectsBadTargets) {
  test::TempDir tmp;
  writeTextAtomic(tmp / "file", "precious");
  EXPECT_THROW(StageOutput(tmp / "file", identity(), {}), InputError);
  EXPECT_EQ(readTextFile(tmp / "file"), "precious");
  EXPECT_FALSE(fs::exists(tmp / "file.partial"));

  fs::create_directories(tmp / "mine");
  writeTextAtomic(tmp / "mine/notes.txt", "keep");
  EXPECT_THROW(StageOutput(tmp / "mine", identity(), {}), InputError);  // not an artifact

  fs::create_directories(tmp / "seq");
  EXPECT_THROW(StageOutput(tmp / "seq/out", identity(), {tmp / "seq"}), InputError);
  EXPECT_THROW(StageOutput(tmp / "seq", identity(), {tmp / "seq/depth"}), InputError);
  EXPECT_NO_THROW(StageOutput::checkTarget(tmp / "seq2", {tmp / "seq"}));
}

}  // namespace
}  // namespace simulcap
