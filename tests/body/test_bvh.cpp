#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "Expect.h"
#include "TempDir.h"
#include "base/Error.h"
#include "body/Bvh.h"

namespace simulcap {
namespace {

const std::filesystem::path kCmu = SIMULCAP_CMU_DIR;

std::string replaceAll(std::string s, const std::string& from, const std::string& to) {
  for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) {
    s.replace(p, from.size(), to);
  }
  return s;
}

/// A small valid file: root with 6 channels, a chain of two joints, an End Site.
/// Line numbers matter for the error tests (line 7 = the JOINT's CHANNELS line).
const char* kSmall =
    "HIERARCHY\n"                                                            // 1
    "ROOT Hips\n"                                                            // 2
    "{\n"                                                                    // 3
    "\tOFFSET 0 0 0\n"                                                       // 4
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"  // 5
    "\tJOINT Knee\n"                                                         // 6
    "\t{\n"                                                                  // 7
    "\t\tOFFSET 0 -1 0\n"                                                    // 8
    "\t\tCHANNELS 3 Xrotation Yrotation Zrotation\n"                         // 9
    "\t\tEnd Site\n"                                                         // 10
    "\t\t{\n"                                                                // 11
    "\t\t\tOFFSET 0 -2 0\n"                                                  // 12
    "\t\t}\n"                                                                // 13
    "\t}\n"                                                                  // 14
    "}\n"                                                                    // 15
    "MOTION\n"                                                               // 16
    "Frames: 3\n"                                                            // 17
    "Frame Time: 0.0333333\n"                                                // 18
    "0 1 0 0 0 0 0 0 0\n"                                                    // 19
    "1 1 0 90 0 0 90 0 0\n"                                                  // 20
    "2 1 0 0 0 0 0 90 90\n";                                                 // 21

TEST(Bvh, ParsesSmallHierarchy) {
  const BvhMotion m = parseBvh(kSmall, "small.bvh");
  ASSERT_EQ(m.joints.size(), 3u);
  EXPECT_EQ(m.joints[0].name, "Hips");
  EXPECT_EQ(m.joints[1].name, "Knee");
  EXPECT_EQ(m.joints[1].parent, 0);
  EXPECT_TRUE(m.joints[2].endSite);
  EXPECT_EQ(m.joints[2].name, "Knee_End");
  EXPECT_EQ(m.joints[2].parent, 1);
  EXPECT_EQ(m.channelCount, 9);
  EXPECT_EQ(m.joints[1].firstChannel, 6);
  EXPECT_EQ(m.frameCount, 3);
  EXPECT_NEAR(m.frameTime, 0.0333333, 1e-12);
  EXPECT_EQ(m.values.size(), 27u);
  EXPECT_EQ(m.joints[0].line, 2);
  EXPECT_EQ(m.findJoint("Knee"), 1);
  EXPECT_EQ(m.findJoint("knee"), -1);
}

TEST(Bvh, GlobalTransformsFollowTheListedRotationOrder) {
  const BvhMotion m = parseBvh(kSmall, "small.bvh");
  // Frame 0: rest pose shifted by the root position (position channels replace OFFSET).
  auto g = bvhGlobalTransforms(m, 0);
  EXPECT_TRUE(g[0].translation().isApprox(Eigen::Vector3d(0, 1, 0)));
  EXPECT_TRUE(g[2].translation().isApprox(Eigen::Vector3d(0, -2, 0), 1e-12));
  // Frame 1: root Zrotation 90 turns the knee offset (0,-1,0) to (1,0,0); the knee's
  // Xrotation 90 then turns the end (0,-2,0) to (0,0,-2) in the knee frame.
  g = bvhGlobalTransforms(m, 1);
  EXPECT_TRUE(g[1].translation().isApprox(Eigen::Vector3d(2, 1, 0), 1e-12));
  EXPECT_NEAR((g[2].translation() - Eigen::Vector3d(2, 1, -2)).norm(), 0.0, 1e-12);
  // Frame 2: knee "Xrotation Yrotation Zrotation" = (0, 90, 90): R = Rx(0) Ry(90) Rz(90);
  // Rz(90) (0,-2,0) = (2,0,0), then Ry(90) (2,0,0) = (0,0,-2).
  g = bvhGlobalTransforms(m, 2);
  const Eigen::Vector3d end = g[2].translation() - g[1].translation();
  EXPECT_NEAR((end - Eigen::Vector3d(0, 0, -2)).norm(), 0.0, 1e-12) << end.transpose();
  // Rest positions.
  const auto rest = bvhRestPositions(m);
  EXPECT_TRUE(rest[2].isApprox(Eigen::Vector3d(0, -3, 0)));
}

TEST(Bvh, ImportsMotionBuilderFriendlyCmuClips) {
  const BvhMotion walk = readBvh(kCmu / "02_01.bvh");
  EXPECT_EQ(walk.frameCount, 344);
  EXPECT_EQ(walk.channelCount, 96);
  EXPECT_NEAR(walk.frameTime, 0.0083333, 1e-12);
  EXPECT_NEAR(walk.fps(), 120.0, 0.01);
  for (const char* n : {"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "Spine",
                        "Spine1", "Neck", "Neck1", "Head", "LeftShoulder", "LeftArm",
                        "LeftForeArm", "LeftHand", "RightHand"}) {
    EXPECT_GE(walk.findJoint(n), 0) << n;
  }
  const BvhJoint& hips = walk.joints[0];
  ASSERT_EQ(hips.channels.size(), 6u);
  EXPECT_EQ(hips.channels[0], BvhChannel::kXposition);
  EXPECT_EQ(hips.channels[3], BvhChannel::kZrotation);
  EXPECT_EQ(hips.channels[5], BvhChannel::kXrotation);
  EXPECT_DOUBLE_EQ(walk.frame(1)[0], 10.4194);
  EXPECT_DOUBLE_EQ(walk.frame(343)[95], walk.values.back());

  const BvhMotion play = readBvh(kCmu / "01_14.bvh");
  EXPECT_EQ(play.frameCount, 2339);
  EXPECT_EQ(play.values.size(), 2339u * 96u);
}

TEST(Bvh, ImportsThreeDsMaxFriendlyCmuClipsWithMixedLineEndings) {
  const std::string raw = test::readBytes(kCmu / "131_01.bvh");
  ASSERT_NE(raw.find("\r\n"), std::string::npos);  // the file mixes CRLF and LF
  const BvhMotion walk = readBvh(kCmu / "131_01.bvh");
  EXPECT_EQ(walk.frameCount, 994);
  EXPECT_EQ(walk.channelCount, 96);
  for (const char* n : {"LeftHip", "LeftKnee", "LeftAnkle", "Chest", "Chest2", "LeftCollar",
                        "LeftShoulder", "LeftElbow", "LeftWrist", "lowerback", "lhand"}) {
    EXPECT_GE(walk.findJoint(n), 0) << n;
  }
  // The arms list "Zrotation Xrotation Yrotation".
  const BvhJoint& elbow = walk.joints[walk.findJoint("LeftElbow")];
  ASSERT_EQ(elbow.channels.size(), 3u);
  EXPECT_EQ(elbow.channels[1], BvhChannel::kXrotation);
  EXPECT_EQ(elbow.channels[2], BvhChannel::kYrotation);
  EXPECT_NEAR(elbow.offset.y(), -4.25106, 1e-12);

  const BvhMotion hop = readBvh(kCmu / "131_03.bvh");
  EXPECT_EQ(hop.frameCount, 1102);
}

TEST(Bvh, LineEndingsDoNotMatter) {
  const std::string lf = test::readBytes(kCmu / "02_01.bvh");
  const BvhMotion a = parseBvh(lf, "lf.bvh");
  const BvhMotion b = parseBvh(replaceAll(lf, "\n", "\r\n"), "crlf.bvh");
  const BvhMotion c = parseBvh(replaceAll(lf, "\n", "\r"), "cr.bvh");
  for (const BvhMotion* m : {&b, &c}) {
    ASSERT_EQ(m->joints.size(), a.joints.size());
    for (size_t j = 0; j < a.joints.size(); ++j) {
      EXPECT_EQ(m->joints[j].name, a.joints[j].name);
      EXPECT_EQ(m->joints[j].line, a.joints[j].line);
    }
    EXPECT_EQ(m->values, a.values);
  }
  // Tabs and extra spaces, CRLF line numbers in errors.
  std::string messy = replaceAll(replaceAll(kSmall, "\t", " \t  "), "\n", "\r\n");
  EXPECT_EQ(parseBvh(messy, "messy.bvh").values, parseBvh(kSmall, "small.bvh").values);
  messy = replaceAll(messy, "2 1 0 0 0 0 0 90 90", "2 1 0 0 0 0 0 90");
  test::expectInputError([&] { parseBvh(messy, "messy.bvh"); }, "messy.bvh", "line 21");
}

TEST(Bvh, FormatRoundTrips) {
  const BvhMotion a = readBvh(kCmu / "131_01.bvh");
  const BvhMotion b = parseBvh(formatBvh(a), "copy.bvh");
  ASSERT_EQ(b.joints.size(), a.joints.size());
  for (size_t j = 0; j < a.joints.size(); ++j) {
    EXPECT_EQ(b.joints[j].name, a.joints[j].name);
    EXPECT_EQ(b.joints[j].parent, a.joints[j].parent);
    EXPECT_EQ(b.joints[j].channels, a.joints[j].channels);
    EXPECT_TRUE(b.joints[j].offset.isApprox(a.joints[j].offset, 1e-6));
  }
  ASSERT_EQ(b.values.size(), a.values.size());
  for (size_t i = 0; i < a.values.size(); ++i) ASSERT_NEAR(b.values[i], a.values[i], 1e-6);
  EXPECT_DOUBLE_EQ(b.frameTime, a.frameTime);
}

struct BadCase {
  const char* what;
  std::string from, to;
  std::string expect;  // part of the message, with the line
};

TEST(Bvh, MalformedFilesNameTheFileAndLine) {
  const std::string good = kSmall;
  const std::vector<BadCase> cases = {
      {"missing channel count", "CHANNELS 3 Xrotation", "CHANNELS Xrotation",
       "line 9: missing channel count"},
      {"invalid channel count", "CHANNELS 3 Xrotation", "CHANNELS three Xrotation",
       "line 9: invalid channel count"},
      {"unknown channel", "Xrotation Yrotation Zrotation\n", "Xrotation Wrotation Zrotation\n",
       "line 9: unknown channel name 'Wrotation'"},
      {"count larger than the list", "CHANNELS 3 Xrotation", "CHANNELS 4 Xrotation",
       "line 9: CHANNELS declares 4 channels but lists 3"},
      {"truncated motion", "2 1 0 0 0 0 0 90 90\n", "", "truncated MOTION block"},
      {"too few values", "1 1 0 90 0 0 90 0 0", "1 1 0 90 0 0 90 0",
       "line 20: frame 1 has 8 values, expected 9 (too few)"},
      {"too many values", "1 1 0 90 0 0 90 0 0", "1 1 0 90 0 0 90 0 0 7",
       "line 20: frame 1 has 10 values, expected 9 (too many)"},
      {"malformed frame number", "1 1 0 90 0 0 90 0 0", "1 1 0 9O 0 0 90 0 0",
       "line 20: malformed number '9O'"},
      {"malformed offset", "OFFSET 0 -1 0", "OFFSET 0 -1.2.3 0", "line 8: malformed number"},
      {"short offset", "OFFSET 0 -1 0", "OFFSET 0 -1", "line 8: OFFSET needs 3 numbers"},
      {"non-finite", "1 1 0 90 0 0 90 0 0", "1 1 0 nan 0 0 90 0 0", "line 20: non-finite"},
      {"missing close brace", "\t}\n}\nMOTION", "\t}\nMOTION",
       "line 15: unbalanced braces: 'Hips' opened at line 2 is not closed before MOTION"},
      {"extra close brace", "}\nMOTION", "}\n}\nMOTION",
       "line 16: unbalanced braces: '}' without a matching '{'"},
      {"missing open brace", "\tJOINT Knee\n\t{\n", "\tJOINT Knee\n",
       "line 7: expected '{' after 'Knee'"},
      {"missing frames", "Frames: 3\n", "", "line 17: expected 'Frames:'"},
      {"bad frame count", "Frames: 3", "Frames: -3", "line 17: invalid frame count"},
      {"zero frame time", "Frame Time: 0.0333333", "Frame Time: 0", "line 18: Frame Time must be positive"},
      {"no hierarchy", "HIERARCHY\n", "", "expected HIERARCHY"},
      {"no motion", "MOTION\nFrames: 3\nFrame Time: 0.0333333\n0 1 0 0 0 0 0 0 0\n1 1 0 90 0 0 90 0 0\n2 1 0 0 0 0 0 90 90\n",
       "", "no MOTION section"},
  };
  test::TempDir dir;
  for (const BadCase& c : cases) {
    const size_t at = good.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.what;
    std::string bad = good;
    bad.replace(at, c.from.size(), c.to);
    const auto path = dir / (std::string(c.what) + ".bvh");
    test::writeBytes(path, bad);
    const std::string msg = test::expectInputError([&] { readBvh(path); }, path, c.expect);
    EXPECT_FALSE(msg.empty()) << c.what;
  }
  // A missing file is an InputError too.
  test::expectInputError([&] { readBvh(dir / "none.bvh"); }, dir / "none.bvh");
}

TEST(Bvh, AcceptsVariantsOfTheStandard) {
  // Lower-case channel names, "{" on the keyword's line, a joint name with a space, two
  // roots, no channels on a joint, blank lines and trailing blanks in MOTION.
  const std::string text =
      "HIERARCHY\nROOT A {\n OFFSET 1 2 3\n CHANNELS 3 xposition yposition zposition\n"
      " JOINT Left Arm {\n  OFFSET 1 0 0\n  End Site {\n   OFFSET 1 0 0\n  }\n }\n}\n"
      "ROOT B\n{\n OFFSET 0 0 0\n CHANNELS 1 Yrotation\n}\n"
      "MOTION\n\nFrames:   2\nFrame Time:\t0.5\n\n4 5 6 90  \n\n+7 8 9 -90\n\n";
  const BvhMotion m = parseBvh(text, "variant.bvh");
  ASSERT_EQ(m.joints.size(), 4u);
  EXPECT_EQ(m.joints[1].name, "Left Arm");
  EXPECT_TRUE(m.joints[1].channels.empty());
  EXPECT_EQ(m.joints[3].parent, -1);
  EXPECT_EQ(m.joints[3].firstChannel, 3);
  EXPECT_EQ(m.frameCount, 2);
  EXPECT_DOUBLE_EQ(m.frame(1)[0], 7.0);
  const auto g = bvhGlobalTransforms(m, 0);
  EXPECT_TRUE(g[2].translation().isApprox(Eigen::Vector3d(6, 5, 6)));
  EXPECT_NEAR((g[3].linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 0, 1e-12);
}

}  // namespace
}  // namespace simulcap
