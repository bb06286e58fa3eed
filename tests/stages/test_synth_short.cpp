// The short synthetic preset (the stage tests' sequence with a realistic turn-around):
// generated once per ctest run (the synth-short fixture, tests/support/SynthFixture.h).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "SynthChecks.h"
#include "SynthFixture.h"
#include "body/BodyModelIO.h"
#include "body/SynthMotion.h"
#include "io/PlyIO.h"
#include "io/RgbdSequence.h"

namespace simulcap::test {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

class SynthShort : public SynthSequenceTest<kSynthShort> {};

TEST_F(SynthShort, TurnsAroundAtTheSpeedOfThePapersSubjects) {
  const RgbdSequence seq = RgbdSequence::open(dir());
  EXPECT_NO_THROW(seq.validateFull());
  ASSERT_TRUE(seq.turnaround() && seq.performance());
  const int turn = seq.turnaround()->end - seq.turnaround()->first;
  EXPECT_EQ(turn, 91);  // 3 s at 30 fps, both ends
  EXPECT_EQ(seq.performance()->end - seq.performance()->first, 45);  // 0.5 s blend + 1 s
  const PoseSequence poses = readPoseSequence(dir() / "gt/body/poses.json");
  ASSERT_EQ(static_cast<int>(poses.frames.size()), seq.frameCount());
  const std::vector<double> yaw = rootYawPerFrame(poses);
  EXPECT_NEAR(std::abs(yaw[turn - 1] - yaw[0]), 2 * 3.14159265358979323846, 1e-6);
  double fastest = 0;
  for (int i = 1; i < turn; ++i) fastest = std::max(fastest, std::abs(yaw[i] - yaw[i - 1]));
  // 4 degrees per frame on average, at most 5.3 (tiny turns at 16).
  EXPECT_LT(fastest, 5.5 * kDeg);
  EXPECT_GT(fastest, 4.0 * kDeg);
}

TEST_F(SynthShort, TurnsAroundWithTheTrouserLegsApart) {
  const RgbdSequence seq = RgbdSequence::open(dir());
  for (int i = 0; i < seq.turnaround()->end; i += 10) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d", i);
    EXPECT_GT(trouserLegGap(readPly(dir() / "gt/mesh" / name / "lower.ply"), seq.gtJoints()[i]),
              0.05)
        << "frame " << i;
  }
}

}  // namespace
}  // namespace simulcap::test
