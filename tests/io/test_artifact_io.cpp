// Round trips and bad-input handling of the artifact formats: EXR, PLY, GLB.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "Expect.h"
#include "TempDir.h"
#include "base/Error.h"
#include "io/ExrIO.h"
#include "io/GlbIO.h"
#include "io/PlyIO.h"
#include "mesh/TriMesh.h"

namespace simulcap {
namespace {

using test::expectInputError;
using test::readBytes;
using test::TempDir;
using test::writeBytes;
namespace fs = std::filesystem;

/// @brief Copies the first @p keep bytes of @p from to @p to.
void truncateCopy(const fs::path& from, const fs::path& to, std::size_t keep) {
  writeBytes(to, readBytes(from).substr(0, keep));
}

bool sameBits(const cv::Mat& a, const cv::Mat& b) {
  if (a.type() != b.type() || a.size() != b.size()) return false;
  for (int y = 0; y < a.rows; ++y) {
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  }
  return true;
}

/// @brief Floats that a lossy or half-float path would not keep: denormals, -0, huge.
cv::Mat trickyFloats(int rows, int cols, int channels) {
  cv::Mat m(rows, cols, CV_MAKETYPE(CV_32F, channels));
  float* p = m.ptr<float>(0);
  for (std::size_t i = 0; i < m.total() * channels; ++i) {
    p[i] = static_cast<float>(std::sin(0.37 * i) * std::pow(10.0, static_cast<int>(i % 11) - 5));
  }
  p[0] = -0.0f;
  p[1] = std::numeric_limits<float>::denorm_min();
  p[2] = 3.0e38f;
  p[3] = 1.2345678f;
  return m;
}

TriMesh coloredSphere() {
  TriMesh m = makeUvSphere(Vec3f(0.1f, -0.2f, 1.5f), 0.3f, 8, 12);
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    m.colors.emplace_back(static_cast<std::uint8_t>(i * 7), static_cast<std::uint8_t>(255 - i),
                          static_cast<std::uint8_t>(i * 31));
  }
  return m;
}

void expectSameMesh(const TriMesh& a, const TriMesh& b) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.faces.size(), b.faces.size());
  ASSERT_EQ(a.normals.size(), b.normals.size());
  ASSERT_EQ(a.colors.size(), b.colors.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i) EXPECT_EQ(a.vertices[i], b.vertices[i]) << i;
  for (std::size_t i = 0; i < a.faces.size(); ++i) EXPECT_EQ(a.faces[i], b.faces[i]) << i;
  for (std::size_t i = 0; i < a.normals.size(); ++i) EXPECT_EQ(a.normals[i], b.normals[i]) << i;
  for (std::size_t i = 0; i < a.colors.size(); ++i) EXPECT_EQ(a.colors[i], b.colors[i]) << i;
}

// ---- EXR -------------------------------------------------------------------------

TEST(ExrIO, SingleChannelRoundTripIsBitExact) {
  TempDir dir;
  const cv::Mat depth = trickyFloats(23, 37, 1);
  writeDepthExr(dir / "depth.exr", depth);
  EXPECT_TRUE(sameBits(readExr(dir / "depth.exr"), depth));
  writeExr(dir / "error.exr", depth);  // channel "Y"
  EXPECT_TRUE(sameBits(readExr(dir / "error.exr"), depth));
  // Only the final files remain: no temporary left behind.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 2);
}

TEST(ExrIO, ThreeAndFourChannelRoundTripsAreBitExact) {
  TempDir dir;
  const cv::Mat rgb = trickyFloats(9, 14, 3);
  const cv::Mat rgba = trickyFloats(5, 6, 4);
  writeExr(dir / "rgb.exr", rgb);
  writeExr(dir / "rgba.exr", rgba);
  EXPECT_TRUE(sameBits(readExr(dir / "rgb.exr"), rgb));
  EXPECT_TRUE(sameBits(readExr(dir / "rgba.exr"), rgba));
}

TEST(ExrIO, RejectsMissingCorruptAndTruncatedFiles) {
  TempDir dir;
  expectInputError([&] { readExr(dir / "missing.exr"); }, dir / "missing.exr", "missing");
  writeBytes(dir / "garbage.exr", "this is not an EXR image at all");
  expectInputError([&] { readExr(dir / "garbage.exr"); }, dir / "garbage.exr", "not an OpenEXR");

  writeExr(dir / "good.exr", trickyFloats(64, 64, 1));
  const std::size_t size = fs::file_size(dir / "good.exr");
  truncateCopy(dir / "good.exr", dir / "truncated.exr", size / 2);
  expectInputError([&] { readExr(dir / "truncated.exr"); }, dir / "truncated.exr");
  std::string bytes = readBytes(dir / "good.exr");  // scrambled pixel data
  for (std::size_t i = bytes.size() / 2; i < bytes.size(); ++i)
    bytes[i] = static_cast<char>(i * 13);
  writeBytes(dir / "scrambled.exr", bytes);
  expectInputError([&] { readExr(dir / "scrambled.exr"); }, dir / "scrambled.exr");
}

TEST(ExrIO, RejectsNaNUnlessAllowed) {
  TempDir dir;
  cv::Mat depth(4, 5, CV_32FC1, cv::Scalar(1.5));
  depth.at<float>(2, 3) = std::numeric_limits<float>::quiet_NaN();
  depth.at<float>(3, 4) = std::numeric_limits<float>::infinity();
  writeDepthExr(dir / "nan.exr", depth);
  expectInputError([&] { readExr(dir / "nan.exr"); }, dir / "nan.exr",
                   "NaN or Inf at pixel (3, 2)");
  const cv::Mat allowed = readExr(dir / "nan.exr", NonFinite::kAllow);
  EXPECT_TRUE(std::isnan(allowed.at<float>(2, 3)));
  EXPECT_TRUE(std::isinf(allowed.at<float>(3, 4)));
  EXPECT_EQ(allowed.at<float>(0, 0), 1.5f);
}

TEST(ExrIO, WriterRejectsUnsupportedImages) {
  TempDir dir;
  EXPECT_THROW(writeExr(dir / "a.exr", cv::Mat(2, 2, CV_8UC1)), std::invalid_argument);
  EXPECT_THROW(writeExr(dir / "b.exr", cv::Mat(2, 2, CV_32FC2)), std::invalid_argument);
  EXPECT_THROW(writeExr(dir / "c.exr", cv::Mat()), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir / "a.exr"));
}

// ---- PLY -------------------------------------------------------------------------

const char* kAsciiPly =
    "ply\n"
    "format ascii 1.0\n"
    "comment written by hand\n"
    "element vertex 5\n"
    "property float x\nproperty float y\nproperty float z\n"
    "property float nx\nproperty float ny\nproperty float nz\n"
    "property uchar red\nproperty uchar green\nproperty uchar blue\n"
    "element face 2\n"
    "property list uchar int vertex_indices\n"
    "end_header\n"
    "0 0 0 0 0 1 255 0 0\n"
    "1 0 0 0 0 1 0 255 0\n"
    "1 1 0 0 0 1 0 0 255\n"
    "0 1 0.5 0 0 -1 10 20 30\n"
    "-2.25 3.125 1e-3 1 0 0 1 2 3\n"
    "4 0 1 2 3\n"
    "3 4 2 1\n";

TEST(PlyIO, ReadsHandWrittenAsciiAndTriangulatesPolygons) {
  TempDir dir;
  writeBytes(dir / "quad.ply", kAsciiPly);
  const TriMesh m = readPly(dir / "quad.ply");
  ASSERT_EQ(m.vertexCount(), 5u);
  EXPECT_EQ(m.vertices[3], Vec3f(0, 1, 0.5f));
  EXPECT_EQ(m.vertices[4], Vec3f(-2.25f, 3.125f, 1e-3f));
  ASSERT_TRUE(m.hasNormals());
  EXPECT_EQ(m.normals[3], Vec3f(0, 0, -1));
  ASSERT_TRUE(m.hasColors());
  EXPECT_EQ(m.colors[3], Rgb8(10, 20, 30));
  EXPECT_EQ(m.colors[0], Rgb8(255, 0, 0));
  ASSERT_EQ(m.faceCount(), 3u);  // the quad is fanned into two triangles
  EXPECT_EQ(m.faces[0], Vec3i(0, 1, 2));
  EXPECT_EQ(m.faces[1], Vec3i(0, 2, 3));
  EXPECT_EQ(m.faces[2], Vec3i(4, 2, 1));

  const std::string ascii = kAsciiPly;  // a last line without newline is complete too
  writeBytes(dir / "no-newline.ply", ascii.substr(0, ascii.size() - 1));
  expectSameMesh(readPly(dir / "no-newline.ply"), m);
}

TEST(PlyIO, BinaryRoundTripIsExact) {
  TempDir dir;
  const TriMesh sphere = coloredSphere();
  writePly(dir / "sphere.ply", sphere);
  expectSameMesh(readPly(dir / "sphere.ply"), sphere);
  EXPECT_EQ(readBytes(dir / "sphere.ply").rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);

  TriMesh bare = sphere;  // no attributes in, none out
  bare.normals.clear();
  bare.colors.clear();
  writePly(dir / "bare.ply", bare);
  expectSameMesh(readPly(dir / "bare.ply"), bare);
}

TEST(PlyIO, KeepsNonManifoldInputAndVertexOrderExactly) {
  // Everything a halfedge mesh would split, merge or drop: two fans sharing one vertex,
  // an edge with three faces, a repeated and a flipped face, and an isolated vertex (7).
  TempDir dir;
  TriMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back(0.25f * i, std::sin(1.0f * i), 0.5f * (i % 3));
  }
  m.faces = {{0, 1, 2}, {0, 3, 4}, {1, 2, 5}, {1, 2, 6}, {2, 1, 0}, {0, 1, 2}, {3, 5, 6}};
  writePly(dir / "nonmanifold.ply", m);
  expectSameMesh(readPly(dir / "nonmanifold.ply"), m);
}

TEST(PlyIO, RejectsBadInput) {
  TempDir dir;
  expectInputError([&] { readPly(dir / "missing.ply"); }, dir / "missing.ply", "missing");

  writeBytes(dir / "text.ply", "hello, I am not a mesh\n");
  expectInputError([&] { readPly(dir / "text.ply"); }, dir / "text.ply", "not a PLY");

  writePly(dir / "good.ply", coloredSphere());
  const std::size_t size = fs::file_size(dir / "good.ply");
  truncateCopy(dir / "good.ply", dir / "truncated.ply", size - 20);
  expectInputError([&] { readPly(dir / "truncated.ply"); }, dir / "truncated.ply", "truncated");

  std::string ascii = kAsciiPly;
  writeBytes(dir / "short.ply", ascii.substr(0, ascii.rfind("3 4 2 1")));  // one face short
  expectInputError([&] { readPly(dir / "short.ply"); }, dir / "short.ply", "truncated");

  std::string outOfRange = ascii;
  outOfRange.replace(outOfRange.rfind("3 4 2 1"), 7, "3 4 2 9");
  writeBytes(dir / "range.ply", outOfRange);
  expectInputError([&] { readPly(dir / "range.ply"); }, dir / "range.ply", "refers to vertex 9");

  std::string twoVertexFace = ascii;
  twoVertexFace.replace(twoVertexFace.rfind("3 4 2 1"), 7, "2 4 2");
  writeBytes(dir / "degenerate.ply", twoVertexFace);
  expectInputError([&] { readPly(dir / "degenerate.ply"); }, dir / "degenerate.ply", "at least 3");

  std::string garbage = ascii;
  garbage.replace(garbage.find("1 1 0 0 0 1"), 1, "x");
  writeBytes(dir / "garbage.ply", garbage);
  expectInputError([&] { readPly(dir / "garbage.ply"); }, dir / "garbage.ply", "malformed");

  // NaN in a binary file: overwrite vertex 0's x right after the header.
  std::string bytes = readBytes(dir / "good.ply");
  const std::size_t data = bytes.find("end_header\n") + 11;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&bytes[data], &nan, sizeof nan);
  writeBytes(dir / "nan.ply", bytes);
  expectInputError([&] { readPly(dir / "nan.ply"); }, dir / "nan.ply", "vertex 0 is not finite");
}

TEST(PlyIO, WriterRejectsInvalidMeshAndKeepsOldFile) {
  TempDir dir;
  writePly(dir / "mesh.ply", coloredSphere());
  const std::string before = readBytes(dir / "mesh.ply");
  TriMesh bad = coloredSphere();
  bad.faces.push_back(Vec3i(0, 1, 100000));
  EXPECT_THROW(writePly(dir / "mesh.ply", bad), std::invalid_argument);
  EXPECT_TRUE(readBytes(dir / "mesh.ply") == before) << "old file changed";
}

// ---- GLB -------------------------------------------------------------------------

GlbScene avatarScene() {
  GlbScene scene;
  TriMesh body = makeUvSphere(Vec3f(0, 0.2f, 2.0f), 0.25f, 16, 20);
  for (std::size_t i = 0; i < body.vertices.size(); ++i) {  // every 8-bit level appears
    body.colors.emplace_back(static_cast<std::uint8_t>(i % 256),
                             static_cast<std::uint8_t>((3 * i) % 256),
                             static_cast<std::uint8_t>(255 - i % 256));
  }
  TriMesh upper = coloredSphere();
  TriMesh lower = makeQuad(Vec3f(0, 0.5f, 2.0f), Vec3f(0, 0, -1), 0.4f, 3);  // no colours
  scene.meshes = {{"body", body}, {"upper", upper}, {"lower", lower}};
  return scene;
}

/// @brief The JSON chunk of a .glb after checking the container layout.
nlohmann::json glbJson(const fs::path& path) {
  const std::string b = readBytes(path);
  auto u32 = [&](std::size_t at) {
    std::uint32_t v;
    std::memcpy(&v, b.data() + at, 4);
    return v;
  };
  EXPECT_EQ(b.substr(0, 4), "glTF");
  EXPECT_EQ(u32(4), 2u);
  EXPECT_EQ(u32(8), b.size());
  const std::uint32_t jsonLength = u32(12);
  EXPECT_EQ(jsonLength % 4, 0u);
  EXPECT_EQ(u32(16), 0x4E4F534Au);                   // "JSON"
  EXPECT_EQ(u32(20 + jsonLength + 4), 0x004E4942u);  // "BIN\0"
  return nlohmann::json::parse(b.substr(20, jsonLength));
}

TEST(GlbIO, MeshesAndColoursRoundTrip) {
  TempDir dir;
  const GlbScene scene = avatarScene();
  ASSERT_GE(scene.meshes[0].mesh.vertexCount(), 256u);
  writeGlb(dir / "avatar.glb", scene);
  const std::vector<GlbMesh> back = readGlbMeshes(dir / "avatar.glb");
  ASSERT_EQ(back.size(), scene.meshes.size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    EXPECT_EQ(back[i].name, scene.meshes[i].name);
    expectSameMesh(back[i].mesh, scene.meshes[i].mesh);
  }
}

TEST(GlbIO, StoresGltfFrameAndValidContainer) {
  TempDir dir;
  GlbScene scene;
  TriMesh tri;
  tri.vertices = {Vec3f(1, 2, 3), Vec3f(2, 2, 3), Vec3f(1, 3, 4)};
  tri.faces = {Vec3i(0, 1, 2)};
  scene.meshes = {{"tri", tri}};
  writeGlb(dir / "tri.glb", scene);
  const nlohmann::json j = glbJson(dir / "tri.glb");
  ASSERT_EQ(j["meshes"].size(), 1u);
  EXPECT_EQ(j["meshes"][0]["name"], "tri");
  EXPECT_EQ(j["nodes"][0]["name"], "tri");
  const auto& attributes = j["meshes"][0]["primitives"][0]["attributes"];
  EXPECT_FALSE(attributes.contains("NORMAL"));
  EXPECT_FALSE(attributes.contains("COLOR_0"));
  // (x, y, z) in the camera frame is (x, -y, -z) in glTF.
  const auto& position = j["accessors"][attributes["POSITION"].get<int>()];
  EXPECT_EQ(position["min"], nlohmann::json::array({1.0, -3.0, -4.0}));
  EXPECT_EQ(position["max"], nlohmann::json::array({2.0, -2.0, -3.0}));
  EXPECT_TRUE(j["materials"][0]["doubleSided"].get<bool>());

  writeGlb(dir / "avatar.glb", avatarScene());
  const nlohmann::json a = glbJson(dir / "avatar.glb");
  const auto& color =
      a["accessors"][a["meshes"][0]["primitives"][0]["attributes"]["COLOR_0"].get<int>()];
  EXPECT_EQ(color["type"], "VEC3");
  EXPECT_EQ(color["componentType"], 5126);  // FLOAT
}

TEST(GlbIO, RejectsBadInputAndInvalidScenes) {
  TempDir dir;
  expectInputError([&] { readGlbMeshes(dir / "missing.glb"); }, dir / "missing.glb", "missing");
  writeBytes(dir / "text.glb", "{\"asset\": {\"version\": \"2.0\"}}");
  expectInputError([&] { readGlbMeshes(dir / "text.glb"); }, dir / "text.glb", "not a binary glTF");
  writeGlb(dir / "good.glb", avatarScene());
  truncateCopy(dir / "good.glb", dir / "truncated.glb", fs::file_size(dir / "good.glb") / 2);
  expectInputError([&] { readGlbMeshes(dir / "truncated.glb"); }, dir / "truncated.glb");

  EXPECT_THROW(writeGlb(dir / "empty.glb", GlbScene{}), std::invalid_argument);
  GlbScene twice = avatarScene();
  twice.meshes[1].name = "body";
  EXPECT_THROW(writeGlb(dir / "twice.glb", twice), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir / "twice.glb"));
}

}  // namespace
}  // namespace simulcap
