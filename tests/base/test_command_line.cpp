#include <gtest/gtest.h>

#include "base/Error.h"
#include "stage/CommandLine.h"

namespace simulcap {
namespace {

CommandSpec demoSpec() {
  CommandSpec s;
  s.name = "demo";
  s.summary = "a demo stage";
  s.positional("SEQ_DIR", "the sequence");
  s.option("frames", "N", "frames to use", "10");
  s.flag("dry-run", "do nothing");
  return withCommonOptions(s);
}

Arguments parse(std::vector<const char*> argv) {
  argv.insert(argv.begin(), "simulcap-demo");
  return parseCommandLine(demoSpec(), static_cast<int>(argv.size()), argv.data());
}

TEST(CommandLine, ParsesOptionsFlagsAndPositionals) {
  const Arguments a = parse(
      {"seq", "--output", "out", "--frames=7", "--dry-run", "--set", "a.b=1", "--set", "c=2"});
  EXPECT_EQ(a.positional(0), "seq");
  EXPECT_EQ(a.value("output"), "out");
  EXPECT_EQ(a.intValue("frames"), 7);
  EXPECT_TRUE(a.flag("dry-run"));
  EXPECT_FALSE(a.flag("verbose"));
  ASSERT_EQ(a.values("set").size(), 2u);
  EXPECT_EQ(a.values("set")[1], "c=2");
  EXPECT_EQ(a.value("threads"), "0");  // default
}

TEST(CommandLine, Defaults) {
  const Arguments a = parse({"--output", "o", "seq"});
  EXPECT_EQ(a.intValue("frames"), 10);
  EXPECT_FALSE(a.given("frames"));
}

TEST(CommandLine, Errors) {
  EXPECT_THROW(parse({"seq", "--output", "o", "--nope"}), UsageError);
  EXPECT_THROW(parse({"seq"}), UsageError);                      // --output required
  EXPECT_THROW(parse({"--output", "o"}), UsageError);            // positional missing
  EXPECT_THROW(parse({"a", "b", "--output", "o"}), UsageError);  // one too many
  EXPECT_THROW(parse({"seq", "--output"}), UsageError);          // value missing
  EXPECT_THROW(parse({"seq", "--output", "o", "--dry-run=1"}), UsageError);
  EXPECT_THROW(parse({"seq", "--output", "o", "--frames", "1", "--frames", "2"}), UsageError);
  EXPECT_THROW(parse({"seq", "--output", "o", "--frames", "x"}).intValue("frames"), UsageError);
}

TEST(CommandLine, HelpNeedsNothingElseAndListsOptions) {
  const Arguments a = parse({"--help"});
  EXPECT_TRUE(a.given("help"));
  const std::string h = helpText(demoSpec());
  for (const char* s : {"usage: simulcap-demo", "SEQ_DIR", "--frames N", "[default: 10]",
                        "--config FILE", "--set KEY=VALUE", "--threads N", "--seed N", "--verbose",
                        "--quiet", "--output DIR", "exit codes"}) {
    EXPECT_NE(h.find(s), std::string::npos) << s;
  }
}

TEST(CommandLine, RecordedOmitsCosmeticOptions) {
  const auto r =
      parse({"seq", "--output", "o", "--threads", "2", "--quiet", "--frames", "3"}).recorded();
  EXPECT_EQ(r.count("threads"), 0u);
  EXPECT_EQ(r.count("quiet"), 0u);
  EXPECT_EQ(r.count("output"), 0u);
  EXPECT_EQ(r.at("frames").at(0), "3");
}

}  // namespace
}  // namespace simulcap
