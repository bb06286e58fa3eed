#include <gtest/gtest.h>

#include <fstream>

#include "TempDir.h"
#include "base/Error.h"
#include "base/Files.h"
#include "base/Json.h"

namespace simulcap {
namespace {

int countEntries(const fs::path& dir) {
  return static_cast<int>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(Files, AtomicWriteReplacesContent) {
  test::TempDir tmp;
  const fs::path f = tmp / "a.txt";
  writeTextAtomic(f, "one");
  writeTextAtomic(f, "two");
  EXPECT_EQ(readTextFile(f), "two");
  EXPECT_EQ(countEntries(tmp.path()), 1);  // no temporary left behind
}

TEST(Files, FailedWriterLeavesTargetUntouched) {
  test::TempDir tmp;
  const fs::path f = tmp / "a.txt";
  writeTextAtomic(f, "original");
  EXPECT_THROW(writeFileAtomic(f,
                               [](const fs::path& t) {
                                 writeTextFile(t, "half");
                                 throw std::runtime_error("disk full");
                               }),
               std::runtime_error);
  EXPECT_EQ(readTextFile(f), "original");
  EXPECT_EQ(countEntries(tmp.path()), 1);
}

TEST(Files, TemporaryKeepsExtension) {
  EXPECT_EQ(temporarySibling("/x/000001.png").extension(), ".png");
  EXPECT_EQ(temporarySibling("/x/000001.png").parent_path(), "/x");
  EXPECT_EQ(frameFileName(12, ".png"), "000012.png");
}

TEST(Files, MissingFileNamesThePath) {
  try {
    readTextFile("/nonexistent/simulcap/file.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/simulcap/file.json");
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos);
  }
}

TEST(Json, CommentsAllowedAndErrorsGiveLine) {
  test::TempDir tmp;
  writeTextAtomic(tmp / "ok.jsonc", "// header\n{\n  \"a\": 1, /* inline */ \"b\": [1, 2]\n}\n");
  const OrderedJson j = readJsonFile(tmp / "ok.jsonc");
  EXPECT_EQ(j["a"], 1);
  EXPECT_EQ(j["b"].size(), 2u);

  writeTextAtomic(tmp / "bad.json", "{\n  \"a\": 1,\n  \"b\" 2\n}\n");
  try {
    readJsonFile(tmp / "bad.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos);
  }
}

TEST(Json, FieldTypesChecked) {
  const OrderedJson j = OrderedJson::parse(R"({"w": 640, "fx": 525.5, "name": "x"})");
  EXPECT_EQ(jsonField<int>(j, "w", "cam.json"), 640);
  EXPECT_DOUBLE_EQ(jsonField<double>(j, "fx", "cam.json"), 525.5);
  EXPECT_DOUBLE_EQ(jsonField<double>(j, "w", "cam.json"), 640.0);
  EXPECT_THROW(jsonField<int>(j, "fx", "cam.json"), InputError);
  EXPECT_THROW(jsonField<double>(j, "name", "cam.json"), InputError);
  try {
    jsonField<double>(j, "fy", "cam.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "cam.json: missing field \"fy\"");
  }
}

}  // namespace
}  // namespace simulcap
