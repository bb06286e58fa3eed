// scripts/convert_smpl.py on small synthetic .npz files of SMPL's layout (written by a
// Python snippet here), read back with readBodyModel. Needs /usr/bin/python3 with
// python3-numpy (scripts/setup.sh installs it).

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "Expect.h"
#include "TempDir.h"
#include "body/BodyModelIO.h"

namespace simulcap {
namespace {

using test::readBytes;
using test::TempDir;
using test::writeBytes;

constexpr int kVertices = 60;
constexpr int kShapes = 4;

/// Writes OUT.npz in SMPL's layout: n = 60 vertices, B = 4 shapes, 5 nonzero skin weights
/// per vertex (0.5, 0.2, 0.15, 0.1, 0.05 on joints i, i+1, ... mod 24), regressor row j =
/// 0.25 vertex j + 0.75 vertex j + 24, uint32 faces and kintree_table (root 2^32 - 1),
/// posedirs and J present. argv[2]: dense | pickled (J_regressor as a 0-d object array) |
/// badtree | noweights.
const char* kGenerator = R"PY(
import sys
import numpy as np
out, variant = sys.argv[1], sys.argv[2]
n, B = 60, 4
v = np.array([[0.01 * i, 1.0 + 0.005 * i, -0.002 * i] for i in range(n)])
f = np.array([[i, i + 1, i + 2] for i in range(n - 2)], dtype=np.uint32)
sd = np.zeros((n, 3, B))
for i in range(n):
    for a in range(3):
        for b in range(B):
            sd[i, a, b] = 0.001 * (i + 1) * (a + 1) + 0.1 * b
reg = np.zeros((24, n))
for j in range(24):
    reg[j, j] = 0.25
    reg[j, j + 24] = 0.75
w = np.zeros((n, 24))
for i in range(n):
    for s, x in enumerate([0.5, 0.2, 0.15, 0.1, 0.05]):
        w[i, (i + s) % 24] = x
parents = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21]
if variant == "badtree":
    parents[13] = 6
kt = np.array([[p % 2**32 for p in parents], list(range(24))], dtype=np.uint32)
arrays = dict(v_template=v, f=f, shapedirs=sd, J_regressor=reg, weights=w, kintree_table=kt,
              posedirs=np.zeros((n, 3, 207)), J=reg @ v)
if variant == "pickled":
    obj = np.empty((), dtype=object)
    obj[()] = reg
    arrays["J_regressor"] = obj
if variant == "noweights":
    del arrays["weights"]
np.savez(out, **arrays)
)PY";

std::string quote(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

/// Runs @p command through the shell; returns its exit code.
int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct ConvertSmpl : ::testing::Test {
  TempDir dir;

  void SetUp() override {
    ASSERT_EQ(run("/usr/bin/python3 -c 'import numpy' 2>/dev/null"), 0)
        << "convert_smpl.py needs /usr/bin/python3 with python3-numpy (scripts/setup.sh)";
    writeBytes(dir / "gen.py", kGenerator);
  }
  std::filesystem::path npz(const std::string& variant) {
    const auto path = dir / (variant + "_smpl.npz");
    EXPECT_EQ(run("/usr/bin/python3 " + quote(dir / "gen.py") + " " + quote(path) + " " + variant),
              0);
    return path;
  }
  /// Exit code of the converter; its stderr lands in err.txt.
  int convert(const std::filesystem::path& in, const std::filesystem::path& out,
              const std::string& options = "") {
    return run("/usr/bin/python3 " SIMULCAP_SOURCE_DIR "/scripts/convert_smpl.py " + quote(in) +
               " " + quote(out) + " " + options + " 2> " + quote(dir / "err.txt"));
  }
  std::string errors() { return readBytes(dir / "err.txt"); }
};

TEST_F(ConvertSmpl, DenseModelConvertsAndReadsBack) {
  const auto out = dir / "smpl.body";
  ASSERT_EQ(convert(npz("dense"), out), 0) << errors();
  const BodyModel m = readBodyModel(out);  // validates
  EXPECT_EQ(m.name, "dense_smpl");
  ASSERT_EQ(m.vertexCount(), kVertices);
  ASSERT_EQ(m.shapeCount(), kShapes);
  EXPECT_EQ(m.faces.size(), static_cast<std::size_t>(kVertices - 2));
  EXPECT_EQ(m.faces[5], Vec3i(5, 6, 7));
  for (int i : {0, 7, 59}) {
    EXPECT_EQ(m.templateVertices[i],
              Vec3f(static_cast<float>(0.01 * i), static_cast<float>(1.0 + 0.005 * i),
                    static_cast<float>(-0.002 * i)));
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < kShapes; ++b) {
        EXPECT_EQ(m.shapeDirs(3 * i + a, b),
                  static_cast<float>(0.001 * (i + 1) * (a + 1) + 0.1 * b));
      }
    }
    // Top 4 of (0.5, 0.2, 0.15, 0.1, 0.05), renormalised; largest first.
    const float expected[4] = {0.5f / 0.95f, 0.2f / 0.95f, 0.15f / 0.95f, 0.1f / 0.95f};
    for (int s = 0; s < 4; ++s) {
      EXPECT_EQ(m.skinJoints[i][s], (i + s) % kJointCount);
      EXPECT_NEAR(m.skinWeights[i][s], expected[s], 1e-6);
    }
  }
  for (int j = 0; j < kJointCount; ++j) {
    ASSERT_EQ(m.jointRegressor[j].size(), 2u);
    EXPECT_EQ(m.jointRegressor[j][0], std::make_pair(j, 0.25f));
    EXPECT_EQ(m.jointRegressor[j][1], std::make_pair(j + 24, 0.75f));
  }
  // Part labels from the dominant joint.
  EXPECT_EQ(m.partLabels[kLeftElbow], BodyPart::kLeftForearm);
  EXPECT_EQ(m.partLabels[kHead], BodyPart::kHead);
  EXPECT_EQ(m.partLabels[24 + kRightKnee], BodyPart::kRightShin);
  EXPECT_EQ(m.partLabels[kSpine2], BodyPart::kTorso);
  EXPECT_EQ(m.shapeNames[3], "beta_3");
}

TEST_F(ConvertSmpl, ShapeCountCanBeReduced) {
  const auto out = dir / "two.body";
  ASSERT_EQ(convert(npz("dense"), out, "--shapes 2 --name mine"), 0) << errors();
  const BodyModel m = readBodyModel(out);
  EXPECT_EQ(m.shapeCount(), 2);
  EXPECT_EQ(m.name, "mine");
  EXPECT_EQ(convert(npz("dense"), dir / "nine.body", "--shapes 9"), 2);
  EXPECT_NE(errors().find("--shapes 9 but the file has 4"), std::string::npos) << errors();
}

TEST_F(ConvertSmpl, PickledRegressorNeedsConsent) {
  const auto in = npz("pickled");
  const auto out = dir / "p.body";
  EXPECT_EQ(convert(in, out), 2);
  EXPECT_NE(errors().find("--allow-pickle"), std::string::npos) << errors();
  EXPECT_FALSE(std::filesystem::exists(out));
  ASSERT_EQ(convert(in, out, "--allow-pickle"), 0) << errors();
  EXPECT_EQ(readBodyModel(out).jointRegressor[kNeck][1], std::make_pair(kNeck + 24, 0.75f));
}

TEST_F(ConvertSmpl, BadInputExitsTwoNamingTheFileAndWritesNothing) {
  const auto out = dir / "bad.body";
  const auto tree = npz("badtree");
  EXPECT_EQ(convert(tree, out), 2);
  EXPECT_NE(errors().find(tree.string() + ": kintree_table: joint 13 (left_collar) has parent 6"),
            std::string::npos)
      << errors();
  const auto noWeights = npz("noweights");
  EXPECT_EQ(convert(noWeights, out), 2);
  EXPECT_NE(errors().find(noWeights.string() + ": missing key 'weights'"), std::string::npos)
      << errors();
  writeBytes(dir / "junk.npz", "not a zip file");
  EXPECT_EQ(convert(dir / "junk.npz", out), 2);
  EXPECT_NE(errors().find("cannot read as .npz"), std::string::npos) << errors();
  EXPECT_FALSE(std::filesystem::exists(out));
  // Only the inputs and err.txt: no temporary left behind.
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  }
}

}  // namespace
}  // namespace simulcap
