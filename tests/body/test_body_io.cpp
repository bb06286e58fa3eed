// The .body format and pose-sequence files: exact round trips, and every validation error
// raised through readBodyModel / readPoseSequence with the file and the place named.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>

#include "Expect.h"
#include "TempDir.h"
#include "base/Json.h"
#include "body/BodyModelIO.h"

namespace simulcap {
namespace {

using test::expectInputError;
using test::readBytes;
using test::TempDir;
using test::writeBytes;

/// 2 vertices per joint, random positions and shape directions; vertex i is bound to
/// joint i / 2 alone, except i % 4 == 3: 0.6 to its joint, 0.4 to the joint's parent.
BodyModel smallBody() {
  std::mt19937 rng(99);
  std::uniform_real_distribution<float> uni(-1.0f, 1.0f);
  BodyModel m;
  m.name = "io-test";
  const int n = 2 * kJointCount;
  for (int i = 0; i < n; ++i) {
    const int j = i / 2;
    m.templateVertices.emplace_back(uni(rng), uni(rng), uni(rng));
    if (i % 4 == 3) {
      m.skinJoints.push_back({j, std::max(kJointParents[j], 0), 0, 0});
      m.skinWeights.push_back({0.6f, 0.4f, 0.0f, 0.0f});
    } else {
      m.skinJoints.push_back({j, 0, 0, 0});
      m.skinWeights.push_back({1.0f, 0.0f, 0.0f, 0.0f});
    }
    m.partLabels.push_back(static_cast<BodyPart>(i % static_cast<int>(BodyPart::kCount)));
  }
  for (int i = 0; i + 2 < n; ++i) m.faces.emplace_back(i, i + 1, i + 2);
  m.shapeDirs.resize(3 * n, 2);
  for (int r = 0; r < 3 * n; ++r) m.shapeDirs(r, 0) = uni(rng), m.shapeDirs(r, 1) = 0.1f * uni(rng);
  m.shapeNames = {"height", "width"};
  for (int k = 0; k < kJointCount; ++k) m.jointRegressor[k] = {{2 * k, 0.5f}, {2 * k + 1, 0.5f}};
  return m;
}

/// A .body file taken apart: the JSON header and the data section.
struct BodyFile {
  Json header;
  std::string data;

  static BodyFile load(const std::filesystem::path& path) {
    const std::string bytes = readBytes(path);
    std::uint64_t length = 0;
    std::memcpy(&length, bytes.data() + 8, 8);
    return {Json::parse(bytes.substr(16, length)), bytes.substr(16 + length)};
  }
  void save(const std::filesystem::path& path) const {
    std::string text = header.dump();
    text.resize((16 + text.size() + 15) / 16 * 16 - 16, ' ');
    const std::uint64_t length = text.size();
    std::string bytes("SCBODY\n\0", 8);
    bytes.append(reinterpret_cast<const char*>(&length), 8);
    writeBytes(path, bytes + text + data);
  }
  template <class T>
  void set(const char* block, std::size_t index, T value) {
    const std::size_t offset = header["blocks"][block]["offset"].get<std::size_t>();
    std::memcpy(data.data() + offset + index * sizeof(T), &value, sizeof(T));
  }
  template <class T>
  T get(const char* block, std::size_t index) const {
    const std::size_t offset = header["blocks"][block]["offset"].get<std::size_t>();
    T value;
    std::memcpy(&value, data.data() + offset + index * sizeof(T), sizeof(T));
    return value;
  }
};

TEST(BodyModelIO, RoundTripIsExact) {
  TempDir dir;
  const BodyModel m = smallBody();
  ASSERT_EQ(validateBodyModel(m), "");
  const auto path = dir / "small.body";
  writeBodyModel(path, m);
  const BodyModel r = readBodyModel(path);
  EXPECT_EQ(r.name, m.name);
  EXPECT_EQ(r.templateVertices, m.templateVertices);
  EXPECT_EQ(r.faces, m.faces);
  EXPECT_EQ(r.shapeDirs, m.shapeDirs);
  EXPECT_EQ(r.shapeNames, m.shapeNames);
  EXPECT_EQ(r.jointRegressor, m.jointRegressor);
  EXPECT_EQ(r.skinJoints, m.skinJoints);
  EXPECT_EQ(r.skinWeights, m.skinWeights);
  EXPECT_EQ(r.partLabels, m.partLabels);
  // Written again, the bytes are identical.
  writeBodyModel(dir / "again.body", r);
  EXPECT_EQ(readBytes(dir / "again.body"), readBytes(path));
}

TEST(BodyModelIO, FileIsSelfDescribingAndCompact) {
  TempDir dir;
  const BodyModel m = smallBody();
  writeBodyModel(dir / "m.body", m);
  const BodyFile f = BodyFile::load(dir / "m.body");
  EXPECT_EQ(f.header["format"], "simulcap-body");
  EXPECT_EQ(f.header["version"], 1);
  EXPECT_EQ(f.header["vertex_count"], m.vertexCount());
  EXPECT_EQ(f.header["joint_names"][kLeftKnee], "left_knee");
  EXPECT_EQ(f.header["blocks"]["shape_dirs"]["shape"], Json::array({2, m.vertexCount(), 3}));
  for (const auto& [name, block] : f.header["blocks"].items()) {
    EXPECT_EQ(block["offset"].get<std::size_t>() % 16, 0u) << name;
  }
  // Layout of shape_dirs: [S][n][3], i.e. the column-major 3n x S matrix.
  EXPECT_EQ(f.get<float>("shape_dirs", 3 * m.vertexCount() + 3 * 5 + 1), m.shapeDirs(3 * 5 + 1, 1));
  // Payload: n (12 + 12 S + 4 + 16 + 1) + 12 m + 8 nnz + 100, plus alignment padding.
  const std::size_t n = m.vertexCount(),
                    payload = n * (12 + 24 + 21) + 12 * m.faces.size() + 8 * 48 + 100;
  EXPECT_LE(f.data.size(), payload + 16 * 9);
}

/// Writes a valid file, applies @p corrupt to it and expects readBodyModel to name the file
/// and @p problem.
void expectCorruptionRejected(const std::function<void(BodyFile&)>& corrupt,
                              const std::string& problem) {
  TempDir dir;
  const auto path = dir / "bad.body";
  writeBodyModel(path, smallBody());
  BodyFile f = BodyFile::load(path);
  corrupt(f);
  f.save(path);
  expectInputError([&] { readBodyModel(path); }, path, problem);
}

TEST(BodyModelIO, ValidationErrorsNameTheFileAndThePlace) {
  const int n = 2 * kJointCount;
  const std::string of = " of " + std::to_string(n);
  expectCorruptionRejected([](BodyFile& f) { f.set<float>("skin_weights", 4 * 5, 0.93f); },
                           "vertex 5: skin weights sum to 0.93");
  expectCorruptionRejected(
      [](BodyFile& f) {
        const int first = f.get<std::int32_t>("regressor_offsets", kLeftKnee);
        f.set<std::int32_t>("regressor_vertices", first, 20000);
      },
      "joint regressor row left_knee refers to vertex 20000" + of);
  expectCorruptionRejected(
      [](BodyFile& f) {
        const int first = f.get<std::int32_t>("regressor_offsets", kHead);
        f.set<float>("regressor_weights", first, 0.2f);
      },
      "joint regressor row head: weights sum to 0.7");
  expectCorruptionRejected([](BodyFile& f) { f.set<std::int32_t>("regressor_offsets", 1, 0); },
                           "joint regressor row pelvis is empty");
  expectCorruptionRejected([&](BodyFile& f) { f.set<std::int32_t>("faces", 3 * 7 + 1, n + 3); },
                           "face 7 refers to vertex " + std::to_string(n + 3) + of);
  expectCorruptionRejected([](BodyFile& f) { f.set<std::uint8_t>("skin_joints", 4 * 3, 30); },
                           "vertex 3: skin joint 30 of 24");
  expectCorruptionRejected([](BodyFile& f) { f.set<float>("skin_weights", 4 * 4, -0.5f); },
                           "vertex 4: negative skin weight");
  expectCorruptionRejected(
      [](BodyFile& f) { f.set<float>("template_vertices", 3 * 2 + 1, std::nanf("")); },
      "vertex 2: template position is not finite");
  expectCorruptionRejected(
      [&](BodyFile& f) { f.set<float>("shape_dirs", 3 * n + 3 * 6, INFINITY); },
      "shape direction 1 (width): vertex 6 is not finite");
  expectCorruptionRejected([](BodyFile& f) { f.set<std::uint8_t>("part_labels", 9, 40); },
                           "vertex 9: part label 40 of 16");
  expectCorruptionRejected(
      [&](BodyFile& f) { f.header["blocks"]["part_labels"]["shape"] = Json::array({n - 1}); },
      "block \"part_labels\" has shape [" + std::to_string(n - 1) + "], expected [" +
          std::to_string(n) + "]");
  expectCorruptionRejected([](BodyFile& f) { f.header["blocks"].erase("skin_weights"); },
                           "missing block \"skin_weights\"");
  expectCorruptionRejected([](BodyFile& f) { f.header["blocks"]["faces"]["dtype"] = "float32"; },
                           "block \"faces\" has dtype float32, expected int32");
  expectCorruptionRejected([](BodyFile& f) { f.data.resize(f.data.size() - 20); },
                           "block \"part_labels\" lies outside the file (truncated?)");
  expectCorruptionRejected([](BodyFile& f) { f.header["version"] = 2; },
                           "format version 2 is not supported");
  expectCorruptionRejected([](BodyFile& f) { f.header["joint_names"][3] = "spine"; },
                           "joint_names[3] is \"spine\", expected \"spine1\"");
  expectCorruptionRejected([](BodyFile& f) { f.header["joint_parents"][13] = 6; },
                           "joint_parents is not SMPL's kinematic tree");
  expectCorruptionRejected([](BodyFile& f) { f.header["shape_names"] = Json::array({"height"}); },
                           "shape_names must list 2 names");
  expectCorruptionRejected([](BodyFile& f) { f.header.erase("vertex_count"); },
                           "missing field \"vertex_count\"");
  expectCorruptionRejected([](BodyFile& f) { f.header["vertex_count"] = 1 << 30; },
                           "exceed the file");
}

TEST(BodyModelIO, NonBodyFilesAreRejected) {
  TempDir dir;
  writeBytes(dir / "text.body", "hello, this is not a body model at all");
  expectInputError([&] { readBodyModel(dir / "text.body"); }, dir / "text.body",
                   "not a .body file");
  std::string bytes("SCBODY\n\0", 8);
  const std::uint64_t huge = 1 << 20;
  bytes.append(reinterpret_cast<const char*>(&huge), 8);
  writeBytes(dir / "short.body", bytes + "{}");
  expectInputError([&] { readBodyModel(dir / "short.body"); }, dir / "short.body",
                   "exceeds the file");
  expectInputError([&] { readBodyModel(dir / "missing.body"); }, dir / "missing.body", "missing");
}

TEST(BodyModelIO, TruncatedOrCorruptedBytesGiveInputErrorsOnly) {
  TempDir dir;
  const auto good = dir / "good.body", bad = dir / "bad.body";
  writeBodyModel(good, smallBody());
  const std::string bytes = readBytes(good);
  std::mt19937 rng(4);
  int rejected = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::string b = bytes;
    if (trial < 100) {
      b.resize(rng() % bytes.size());
    } else {
      for (int flips = 0; flips < 3; ++flips) b[rng() % b.size()] = static_cast<char>(rng());
    }
    writeBytes(bad, b);
    try {
      readBodyModel(bad);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos);
      ++rejected;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "trial " << trial << ": not an InputError: " << e.what();
    }
  }
  EXPECT_GE(rejected, 100);  // every truncation at least
}

TEST(BodyModelValidation, SizesAndLabelsPerVertex) {
  const BodyModel good = smallBody();
  ASSERT_EQ(validateBodyModel(good), "");
  BodyModel m = good;
  m.partLabels.pop_back();
  EXPECT_EQ(validateBodyModel(m), "47 part labels for 48 vertices");
  m = good;
  m.skinWeights.pop_back();
  EXPECT_NE(validateBodyModel(m).find("skin joints/weights for 48/47 vertices"), std::string::npos);
  m = good;
  m.shapeNames.pop_back();
  EXPECT_EQ(validateBodyModel(m), "1 shape names for 2 shape directions");
  m = good;
  m.shapeDirs.conservativeResize(3 * 48 - 3, 2);
  EXPECT_NE(validateBodyModel(m).find("shape directions have 141 rows"), std::string::npos);
  m = good;
  m.faces[2] = Vec3i(4, 5, 4);
  EXPECT_EQ(validateBodyModel(m), "face 2 repeats a vertex");
  m = good;
  m.jointRegressor[kNeck][0].first = -1;
  EXPECT_EQ(validateBodyModel(m), "joint regressor row neck refers to vertex -1 of 48");
  EXPECT_EQ(validateBodyModel(BodyModel()), "no template vertices");
}

TEST(BodyModelIO, InvalidModelIsNotWritten) {
  TempDir dir;
  const auto path = dir / "keep.body";
  writeBodyModel(path, smallBody());
  const std::string before = readBytes(path);
  BodyModel bad = smallBody();
  bad.skinWeights[10][0] = 0.5f;
  EXPECT_THROW(writeBodyModel(path, bad), std::invalid_argument);
  EXPECT_EQ(readBytes(path), before);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1);
}

PoseSequence randomSequence() {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(-M_PI, M_PI);
  PoseSequence seq;
  seq.fps = 29.97;
  seq.source = "cmu 02_01 \"quoted\"";
  for (int f = 0; f < 4; ++f) {
    BodyPose p;
    for (auto& r : p.rotations) r = Eigen::Vector3d(uni(rng), uni(rng), uni(rng)) / 3.0;
    p.translation = Eigen::Vector3d(uni(rng), 0.9 + 1e-17, uni(rng) * 1e-9);
    seq.frames.push_back(p);
  }
  return seq;
}

TEST(PoseSequenceIO, RoundTripIsExact) {
  TempDir dir;
  const PoseSequence seq = randomSequence();
  writePoseSequence(dir / "walk.json", seq);
  const PoseSequence r = readPoseSequence(dir / "walk.json");
  EXPECT_EQ(r.fps, seq.fps);
  EXPECT_EQ(r.source, seq.source);
  ASSERT_EQ(r.frames.size(), seq.frames.size());
  for (std::size_t f = 0; f < seq.frames.size(); ++f) {
    EXPECT_EQ(r.frames[f].toVector(), seq.frames[f].toVector()) << f;
  }
  EXPECT_EQ(r.firstFrame, 0);
  PoseSequence empty;
  writePoseSequence(dir / "empty.json", empty);
  EXPECT_TRUE(readPoseSequence(dir / "empty.json").frames.empty());
}

TEST(PoseSequenceIO, FirstFrameRoundTripsAndOldFilesRead) {
  TempDir dir;
  PoseSequence seq = randomSequence();
  seq.firstFrame = 7;  // the file covers frames 7, 8, ... of its sequence
  writePoseSequence(dir / "part.json", seq);
  EXPECT_EQ(readPoseSequence(dir / "part.json").firstFrame, 7);
  // A file written before first_frame existed starts at frame 0.
  Json j = Json::parse(readBytes(dir / "part.json"));
  j.erase("first_frame");
  writeBytes(dir / "old.json", j.dump(1));
  EXPECT_EQ(readPoseSequence(dir / "old.json").firstFrame, 0);
  seq.firstFrame = -1;
  EXPECT_THROW(writePoseSequence(dir / "bad.json", seq), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.json"));
}

TEST(PoseSequenceIO, RestJointsRoundTripAndPosesForAnotherBodyAreRejected) {
  TempDir dir;
  PoseSequence seq = randomSequence();
  JointPositions rest;
  for (int k = 0; k < kJointCount; ++k) rest[k] = Eigen::Vector3d(0.01 * k, 0.9 - 0.03 * k, 0.002 * k);
  seq.restJoints = rest;
  writePoseSequence(dir / "poses.json", seq);
  const PoseSequence back = readPoseSequence(dir / "poses.json");
  ASSERT_TRUE(back.restJoints.has_value());
  for (int k = 0; k < kJointCount; ++k) EXPECT_EQ((*back.restJoints)[k], rest[k]) << k;
  // The body they belong to passes (within a millimetre); another one is named.
  EXPECT_NO_THROW(requirePosesMatchBody(back, rest, dir / "poses.json", "mine.body"));
  JointPositions other = rest;
  other[4].y() += 0.002;
  expectInputError([&] { requirePosesMatchBody(back, other, dir / "poses.json", "other.body"); },
                   dir / "poses.json", "made for another body: rest joint left_knee lies 2.0");
  // A file without rest joints (older files) cannot be checked and passes.
  seq.restJoints.reset();
  writePoseSequence(dir / "old.json", seq);
  const PoseSequence old = readPoseSequence(dir / "old.json");
  EXPECT_FALSE(old.restJoints.has_value());
  EXPECT_NO_THROW(requirePosesMatchBody(old, other, dir / "old.json", "other.body"));
  // bodyRestJoints is the regressed rest skeleton at the shape (smallBody: joint k = the
  // mean of vertices 2k and 2k + 1).
  const BodyModel body = smallBody();
  const Eigen::VectorXd beta = Eigen::Vector2d(0.5, -1.0);
  const JointPositions j0 = bodyRestJoints(body), jb = bodyRestJoints(body, beta);
  for (int k = 0; k < kJointCount; ++k) {
    const Eigen::Vector3d v0 = body.templateVertices[2 * k].cast<double>();
    const Eigen::Vector3d v1 = body.templateVertices[2 * k + 1].cast<double>();
    EXPECT_LT((j0[k] - 0.5 * (v0 + v1)).norm(), 1e-6) << k;
    Eigen::Vector3d shift = Eigen::Vector3d::Zero();
    for (int i : {2 * k, 2 * k + 1})
      for (int c = 0; c < 3; ++c)
        shift[c] += 0.5 * (body.shapeDirs.row(3 * i + c).cast<double>() * beta)(0);
    EXPECT_LT((jb[k] - j0[k] - shift).norm(), 1e-6) << k;
  }
}

/// Writes a valid sequence, edits its JSON with @p edit and expects @p problem.
void expectPoseFileRejected(const std::function<void(Json&)>& edit, const std::string& problem) {
  TempDir dir;
  const auto path = dir / "poses.json";
  writePoseSequence(path, randomSequence());
  Json j = Json::parse(readBytes(path));
  edit(j);
  writeBytes(path, j.dump(1));
  expectInputError([&] { readPoseSequence(path); }, path, problem);
}

TEST(PoseSequenceIO, BadFilesNameTheFileAndTheFrame) {
  expectPoseFileRejected([](Json& j) { j["frames"][1].erase(j["frames"][1].begin()); },
                         "frame 1 has 74 numbers, expected 75 (72 axis-angle + 3 translation)");
  expectPoseFileRejected([](Json& j) { j["frames"][2].push_back(0.0); }, "frame 2 has 76 numbers");
  expectPoseFileRejected([](Json& j) { j["frames"][0][3] = "x"; },
                         "frame 0, value 3 is not a finite number");
  expectPoseFileRejected([](Json& j) { j["frames"][3] = 1.0; }, "frame 3 is not an array");
  expectPoseFileRejected([](Json& j) { j["joint_names"][23] = "right_palm"; },
                         "joint_names[23] is \"right_palm\", expected \"right_hand\"");
  expectPoseFileRejected([](Json& j) { j["joint_names"].erase(0); },
                         "\"joint_names\" must list the 24 SMPL joint names");
  expectPoseFileRejected([](Json& j) { j["fps"] = 0; }, "fps must be > 0");
  expectPoseFileRejected([](Json& j) { j["first_frame"] = -3; },
                         "\"first_frame\" must be an integer >= 0, got -3");
  expectPoseFileRejected([](Json& j) { j["first_frame"] = "2"; },
                         "\"first_frame\" must be an integer >= 0, got \"2\"");
  expectPoseFileRejected([](Json& j) { j["rest_joints"] = Json::array({{0, 0, 0}}); },
                         "\"rest_joints\" must hold the 24 rest joints");
  expectPoseFileRejected(
      [](Json& j) {
        j["rest_joints"] = Json::array();
        for (int k = 0; k < 24; ++k) j["rest_joints"].push_back({0, k == 5 ? Json("a") : Json(1), 0});
      },
      "\"rest_joints\"[5] must be 3 finite numbers");
  expectPoseFileRejected([](Json& j) { j.erase("fps"); }, "missing field \"fps\"");
  expectPoseFileRejected([](Json& j) { j.erase("frames"); }, "missing array \"frames\"");
  expectPoseFileRejected([](Json& j) { j["format"] = "bvh"; },
                         "format is \"bvh\", expected \"simulcap-poses\"");
  TempDir dir;
  writeBytes(dir / "broken.json", "{\"fps\": 30,\n \"frames\": [[1, 2,]]}");
  expectInputError([&] { readPoseSequence(dir / "broken.json"); }, dir / "broken.json",
                   "invalid JSON at line 2");
}

TEST(PoseSequenceIO, HandWrittenFileWithCommentsReads) {
  TempDir dir;
  std::string frame = "[";
  for (int k = 0; k < 75; ++k) frame += (k ? ", " : "") + std::to_string(k == 73 ? 0.9 : 0.0);
  frame += "]";
  Json names = Json::array();
  for (const char* n : kJointNames) names.push_back(n);
  writeBytes(dir / "hand.json", "// rest pose, pelvis 0.9 m up\n{\"fps\": 30, \"joint_names\": " +
                                    names.dump() + ", \"frames\": [" + frame + "]}");
  const PoseSequence seq = readPoseSequence(dir / "hand.json");
  ASSERT_EQ(seq.frames.size(), 1u);
  EXPECT_EQ(seq.frames[0].translation, Eigen::Vector3d(0, 0.9, 0));
  EXPECT_EQ(seq.source, "");
}

}  // namespace
}  // namespace simulcap
