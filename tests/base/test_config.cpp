#include <gtest/gtest.h>

#include "TempDir.h"
#include "base/Error.h"
#include "base/Files.h"
#include "config/Config.h"

namespace simulcap {
namespace {

Config makeDefaults(const test::TempDir& tmp) {
  writeTextAtomic(tmp / "default.jsonc", R"(// defaults
{
  "cloth": {
    "dt": 0.00033,   // Sec. 5
    "steps": 100,
    "material": "middle",
    "damping": { "mode": "force", "value": 0.1 }
  },
  "fit": { "gamma": 240.0 }
})");
  return Config::loadDefaults(tmp / "default.jsonc");
}

TEST(Config, DefaultsAndDottedGet) {
  test::TempDir tmp;
  const Config c = makeDefaults(tmp);
  EXPECT_DOUBLE_EQ(c.get<double>("cloth.dt"), 0.00033);
  EXPECT_EQ(c.get<int>("cloth.steps"), 100);
  EXPECT_EQ(c.get<std::string>("cloth.damping.mode"), "force");
  EXPECT_TRUE(c.has("fit.gamma"));
  EXPECT_FALSE(c.has("fit.eta"));
  EXPECT_THROW(c.get<double>("fit.eta"), UsageError);
}

TEST(Config, OverlayChangesKnownKeys) {
  test::TempDir tmp;
  Config c = makeDefaults(tmp);
  writeTextAtomic(tmp / "hard.jsonc",
                  R"({ "cloth": { "material": "hard", "damping": {"value": 0.2} } })");
  c.overlayFile(tmp / "hard.jsonc");
  EXPECT_EQ(c.get<std::string>("cloth.material"), "hard");
  EXPECT_DOUBLE_EQ(c.get<double>("cloth.damping.value"), 0.2);
  EXPECT_EQ(c.get<std::string>("cloth.damping.mode"), "force");  // untouched sibling
  EXPECT_EQ(c.sources().size(), 2u);
}

TEST(Config, UnknownKeyNamesKeyAndFile) {
  test::TempDir tmp;
  Config c = makeDefaults(tmp);
  writeTextAtomic(tmp / "typo.jsonc", R"({ "cloth": { "stpes": 50 } })");
  try {
    c.overlayFile(tmp / "typo.jsonc");
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("cloth.stpes"), std::string::npos) << msg;
    EXPECT_NE(msg.find("typo.jsonc"), std::string::npos) << msg;
  }
  EXPECT_EQ(c.get<int>("cloth.steps"), 100);
}

TEST(Config, WrongTypeRejected) {
  test::TempDir tmp;
  Config c = makeDefaults(tmp);
  EXPECT_THROW(c.set("cloth.steps=1.5"), InputError);     // integer key
  EXPECT_THROW(c.set("cloth.dt=\"fast\""), InputError);   // number key
  EXPECT_THROW(c.set("cloth.damping=3"), InputError);     // section
  EXPECT_THROW(c.set("cloth.material=[1]"), InputError);  // string key
  c.set("fit.gamma=200");                                 // integer is a number
  EXPECT_DOUBLE_EQ(c.get<double>("fit.gamma"), 200.0);
}

TEST(Config, SetParsesJsonOrBareString) {
  test::TempDir tmp;
  Config c = makeDefaults(tmp);
  c.set("cloth.material=soft");
  c.set("cloth.dt=5e-4");
  c.set("cloth.steps=200");
  EXPECT_EQ(c.get<std::string>("cloth.material"), "soft");
  EXPECT_DOUBLE_EQ(c.get<double>("cloth.dt"), 5e-4);
  EXPECT_EQ(c.get<int>("cloth.steps"), 200);
  EXPECT_THROW(c.set("nokey"), UsageError);
  try {
    c.set("track.l_data=1");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown config key \"track\""), std::string::npos);
  }
}

TEST(Config, SectionsSelectsParts) {
  test::TempDir tmp;
  const Config c = makeDefaults(tmp);
  const OrderedJson s = c.sections({"fit"});
  EXPECT_EQ(s.size(), 1u);
  EXPECT_DOUBLE_EQ(s["fit"]["gamma"].get<double>(), 240.0);
  EXPECT_THROW(c.sections({"nope"}), UsageError);
}

TEST(Config, ProjectDefaultsParse) {
  const Config c = Config::loadDefaults(fs::path(SIMULCAP_SOURCE_DIR) / "configs/default.jsonc");
  EXPECT_TRUE(c.tree().is_object());
  EXPECT_GT(c.tree().size(), 0u);
}

}  // namespace
}  // namespace simulcap
