// Skins, skeletal animations and morph-target animations of the .glb writer, checked by
// loading the files back (readGlbSkinned) and evaluating glTF's skinning rule on them.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "Expect.h"
#include "TempDir.h"
#include "io/GlbIO.h"
#include "mesh/TriMesh.h"

namespace simulcap {
namespace {

namespace fs = std::filesystem;
using test::expectInputError;
using test::readBytes;
using test::TempDir;
using test::writeBytes;
using Frame = GlbScene::Frame;

constexpr double kPi = 3.14159265358979323846;
constexpr int kRings = 9, kAround = 6;

/// @brief A three-joint "arm" along +x: shoulder, elbow, wrist at x = 0.2, 0.5, 0.8, and
/// a tube of 9 rings x 6 vertices (x = 0.1 .. 0.9, radius 0.04) bound rigidly or with
/// dyadic blends between neighbouring joints.
GlbScene armScene(Frame frame) {
  GlbScene scene;
  scene.frame = frame;
  scene.skin.jointNames = {"shoulder", "elbow", "wrist"};
  scene.skin.parents = {-1, 0, 1};
  scene.skin.restJoints = {Vec3f(0.2f, 1.4f, 0.05f), Vec3f(0.5f, 1.4f, 0.05f),
                           Vec3f(0.8f, 1.4f, 0.05f)};
  // Per ring: joints (a, b) with weights (wa, wb).
  const int ja[kRings] = {0, 0, 0, 0, 0, 1, 1, 1, 2};
  const int jb[kRings] = {0, 0, 0, 1, 1, 0, 0, 2, 0};
  const float wa[kRings] = {1, 1, 1, 0.75f, 0.5f, 1, 1, 0.5f, 1};
  GlbMesh arm;
  arm.name = "arm";
  for (int r = 0; r < kRings; ++r) {
    for (int j = 0; j < kAround; ++j) {
      const double phi = 2 * kPi * j / kAround;
      arm.mesh.vertices.emplace_back(0.1f + 0.1f * r, 1.4f + 0.04f * std::cos(phi),
                                     0.05f + 0.04f * std::sin(phi));
      arm.joints.push_back(
          {static_cast<std::uint16_t>(ja[r]), static_cast<std::uint16_t>(jb[r]), 0, 0});
      arm.weights.push_back({wa[r], 1 - wa[r], 0, 0});
    }
  }
  for (int r = 0; r + 1 < kRings; ++r) {
    for (int j = 0; j < kAround; ++j) {
      const int a = r * kAround + j, b = r * kAround + (j + 1) % kAround;
      arm.mesh.faces.emplace_back(a, b + kAround, b);
      arm.mesh.faces.emplace_back(a, a + kAround, b + kAround);
    }
  }
  scene.meshes.push_back(arm);

  GlbAnimation raise;
  raise.name = "raise";
  raise.fps = 30;
  raise.frameCount = 3;
  raise.rotations.assign(3, std::vector<Vec3f>(3, Vec3f::Zero()));
  raise.rotations[1][1] = Vec3f(0, 0, static_cast<float>(kPi / 2));  // elbow 90 deg about z
  raise.rotations[2] = {Vec3f(0, 0.5f, 0), Vec3f(0.7f, 0, 0), Vec3f(0.1f, 0.2f, -0.3f)};
  raise.rootTranslations = {Vec3f::Zero(), Vec3f::Zero(), Vec3f(0.1f, -0.05f, 0.2f)};
  scene.animations.push_back(raise);
  return scene;
}

int vertexOf(int ring, int around) { return ring * kAround + around; }

/// @brief Kinematics.h's rule, independently in double: G_0 = [R_0 | J_0 + t],
/// G_k = G_parent [R_k | J_k - J_parent], A_k = G_k [I | -J_k], v' = sum_k w_k A_k v.
std::vector<Eigen::Vector3d> expectedSkinning(const GlbScene& scene, const GlbAnimation& anim,
                                              int frame) {
  const GlbSkin& skin = scene.skin;
  const std::size_t n = skin.jointCount();
  std::vector<Eigen::Isometry3d> g(n), a(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d r = anim.rotations[frame][k].cast<double>();
    const Eigen::Matrix3d rot = r.norm() > 0
                                    ? Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix()
                                    : Eigen::Matrix3d::Identity();
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.linear() = rot;
    const Eigen::Vector3d j = skin.restJoints[k].cast<double>();
    const int p = skin.parents[k];
    if (p < 0) {
      local.translation() = j + anim.rootTranslations[frame].cast<double>();
      g[k] = local;
    } else {
      local.translation() = j - skin.restJoints[p].cast<double>();
      g[k] = g[p] * local;
    }
    a[k] = g[k] * Eigen::Translation3d(-j);
  }
  const GlbMesh& mesh = scene.meshes[0];
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < mesh.mesh.vertexCount(); ++i) {
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    for (int c = 0; c < 4; ++c) {
      v += mesh.weights[i][c] * (a[mesh.joints[i][c]] * mesh.mesh.vertices[i].cast<double>());
    }
    out.push_back(v);
  }
  return out;
}

/// @brief Node matrix T * R * S of glTF, from a quaternion stored as (x, y, z, w).
Eigen::Matrix4d trs(const Vec3f& t, const Eigen::Vector4f& q, const Vec3f& s) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  const Eigen::Quaterniond quat(q.w(), q.x(), q.y(), q.z());  // Eigen takes w first
  m.block<3, 3>(0, 0) = quat.normalized().toRotationMatrix() * s.cast<double>().asDiagonal();
  m.block<3, 1>(0, 3) = t.cast<double>();
  return m;
}

const GlbChannelData* findChannel(const GlbAnimationData& anim, int joint,
                                  const std::string& path) {
  for (const GlbChannelData& c : anim.channels) {
    if (c.joint == joint && c.path == path) return &c;
  }
  return nullptr;
}

/// @brief glTF's skinning rule on what was read back: joint globals from node TRS along
/// the hierarchy (animated channels at key @p key replacing the rest TRS), joint matrix =
/// global x inverse bind, vertex = sum of weight x joint matrix x vertex (the skinned
/// mesh node's own transform is ignored).
std::vector<Eigen::Vector3d> gltfSkinning(const GlbSkinnedScene& file, const GlbMesh& mesh,
                                          const GlbAnimationData& anim, std::size_t key) {
  const GlbSkinData& skin = file.skin;
  const std::size_t n = skin.jointNames.size();
  std::vector<Eigen::Matrix4d> global(n), joint(n);
  for (std::size_t k = 0; k < n; ++k) {
    GlbNodeTransform t = skin.restTransforms[k];
    if (const GlbChannelData* c = findChannel(anim, static_cast<int>(k), "translation")) {
      t.translation = Eigen::Map<const Vec3f>(&c->values[3 * key]);
    }
    if (const GlbChannelData* c = findChannel(anim, static_cast<int>(k), "rotation")) {
      t.rotation = Eigen::Map<const Eigen::Vector4f>(&c->values[4 * key]);
    }
    const Eigen::Matrix4d local = trs(t.translation, t.rotation, t.scale);
    const int p = skin.parents[k];
    EXPECT_LT(p, static_cast<int>(k));
    global[k] = p < 0 ? local : Eigen::Matrix4d(global[p] * local);
    joint[k] = global[k] * skin.inverseBindMatrices[k].cast<double>();
  }
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < mesh.mesh.vertexCount(); ++i) {
    const Eigen::Vector4d v = mesh.mesh.vertices[i].cast<double>().homogeneous();
    Eigen::Vector4d s = Eigen::Vector4d::Zero();
    for (int c = 0; c < 4; ++c) s += mesh.weights[i][c] * (joint[mesh.joints[i][c]] * v);
    out.push_back(s.head<3>());
  }
  return out;
}

/// @brief The JSON chunk of a .glb (layout checked by test_artifact_io).
nlohmann::json glbJson(const fs::path& path) {
  const std::string b = readBytes(path);
  std::uint32_t length;
  std::memcpy(&length, b.data() + 12, 4);
  return nlohmann::json::parse(b.substr(20, length));
}

TEST(GlbSkin, SkinRoundTripAndInverseBindMatrices) {
  TempDir dir;
  const GlbScene scene = armScene(Frame::kGltf);
  writeGlb(dir / "arm.glb", scene);
  const GlbSkinnedScene file = readGlbSkinned(dir / "arm.glb");
  EXPECT_EQ(file.frame, Frame::kGltf);
  EXPECT_EQ(file.skin.jointNames, scene.skin.jointNames);
  EXPECT_EQ(file.skin.parents, scene.skin.parents);
  ASSERT_EQ(file.meshes.size(), 1u);
  const GlbMesh& arm = file.meshes[0];
  EXPECT_EQ(arm.mesh.vertices, scene.meshes[0].mesh.vertices);
  EXPECT_EQ(arm.mesh.faces, scene.meshes[0].mesh.faces);
  EXPECT_EQ(arm.joints, scene.meshes[0].joints);
  EXPECT_EQ(arm.weights, scene.meshes[0].weights);
  // readGlbMeshes returns the same skinning attributes.
  const std::vector<GlbMesh> plain = readGlbMeshes(dir / "arm.glb");
  ASSERT_EQ(plain.size(), 1u);
  EXPECT_EQ(plain[0].joints, scene.meshes[0].joints);
  EXPECT_EQ(plain[0].weights, scene.meshes[0].weights);

  // Bind pose: translation = offset from the parent, identity rotation; inverse bind
  // matrices times the bind globals (TRS along the hierarchy) are exactly the identity.
  ASSERT_EQ(file.skin.inverseBindMatrices.size(), 3u);
  std::vector<Eigen::Matrix4f> bind(3);
  for (int k = 0; k < 3; ++k) {
    const GlbNodeTransform& t = file.skin.restTransforms[k];
    const int p = scene.skin.parents[k];
    const Vec3f offset = p < 0 ? scene.skin.restJoints[k]
                               : Vec3f(scene.skin.restJoints[k] - scene.skin.restJoints[p]);
    EXPECT_EQ(t.translation, offset) << k;
    EXPECT_EQ(t.rotation, Eigen::Vector4f(0, 0, 0, 1)) << k;
    EXPECT_EQ(t.scale, Vec3f::Ones()) << k;
    Eigen::Matrix4f local = Eigen::Matrix4f::Identity();
    local.block<3, 1>(0, 3) = t.translation;
    bind[k] = p < 0 ? local : Eigen::Matrix4f(bind[p] * local);
    const Eigen::Matrix4f product = file.skin.inverseBindMatrices[k] * bind[k];
    EXPECT_EQ((product - Eigen::Matrix4f::Identity()).cwiseAbs().maxCoeff(), 0.0f) << k;
    // Closed form: translation by minus the rest joint.
    Eigen::Matrix4f expected = Eigen::Matrix4f::Identity();
    expected.block<3, 1>(0, 3) = -scene.skin.restJoints[k];
    EXPECT_LT((file.skin.inverseBindMatrices[k] - expected).cwiseAbs().maxCoeff(), 1e-6f) << k;
  }

  // glTF structure: one skin with its root in the scene, the mesh node references it and
  // has no transform, joints are nested, JOINTS_0 is uint16 and WEIGHTS_0 float.
  const nlohmann::json j = glbJson(dir / "arm.glb");
  ASSERT_EQ(j["skins"].size(), 1u);
  EXPECT_EQ(j["skins"][0]["joints"], nlohmann::json::array({1, 2, 3}));
  EXPECT_EQ(j["skins"][0]["skeleton"], 1);
  EXPECT_EQ(j["scenes"][0]["nodes"], nlohmann::json::array({0, 1}));
  const auto& meshNode = j["nodes"][0];
  EXPECT_EQ(meshNode["skin"], 0);
  EXPECT_FALSE(meshNode.contains("translation") || meshNode.contains("rotation") ||
               meshNode.contains("scale") || meshNode.contains("matrix"));
  EXPECT_EQ(j["nodes"][1]["name"], "shoulder");
  EXPECT_EQ(j["nodes"][1]["children"], nlohmann::json::array({2}));
  EXPECT_EQ(j["nodes"][2]["children"], nlohmann::json::array({3}));
  const auto& attributes = j["meshes"][0]["primitives"][0]["attributes"];
  EXPECT_EQ(j["accessors"][attributes["JOINTS_0"].get<int>()]["componentType"], 5123);
  EXPECT_EQ(j["accessors"][attributes["JOINTS_0"].get<int>()]["type"], "VEC4");
  EXPECT_EQ(j["accessors"][attributes["WEIGHTS_0"].get<int>()]["componentType"], 5126);
  EXPECT_EQ(j["accessors"][j["skins"][0]["inverseBindMatrices"].get<int>()]["type"], "MAT4");
}

/// @brief The skinning rule on the file reproduces the pose, in both frames.
void checkPoseAnimation(Frame frame) {
  TempDir dir;
  const GlbScene scene = armScene(frame);
  writeGlb(dir / "arm.glb", scene);
  const GlbSkinnedScene file = readGlbSkinned(dir / "arm.glb");
  EXPECT_EQ(file.frame, frame);
  ASSERT_EQ(file.animations.size(), 1u);
  const GlbAnimationData& anim = file.animations[0];
  EXPECT_EQ(anim.name, "raise");
  ASSERT_EQ(anim.channels.size(), 4u);  // rotation of every joint + root translation
  for (int k = 0; k < 3; ++k) {
    const GlbChannelData* c = findChannel(anim, k, "rotation");
    ASSERT_NE(c, nullptr) << k;
    EXPECT_EQ(c->interpolation, "LINEAR");
    EXPECT_EQ(c->components, 4);
    EXPECT_EQ(c->times, (std::vector<float>{0.0f, 1.0f / 30, 2.0f / 30}));
    EXPECT_EQ(c->node, scene.skin.jointNames[k]);
  }
  const GlbChannelData* root = findChannel(anim, 0, "translation");
  ASSERT_NE(root, nullptr);
  EXPECT_EQ(root->interpolation, "LINEAR");
  EXPECT_EQ(findChannel(anim, 1, "translation"), nullptr);
  // Root translation = rest position + translation.
  EXPECT_EQ(Vec3f(Eigen::Map<const Vec3f>(&root->values[6])),
            Vec3f(scene.skin.restJoints[0] + scene.animations[0].rootTranslations[2]));

  // Quaternion order (x, y, z, w): the elbow's 90 degrees about z at frame 1.
  const GlbChannelData* elbow = findChannel(anim, 1, "rotation");
  const float h = static_cast<float>(std::sqrt(0.5));
  EXPECT_NEAR(elbow->values[4 + 0], 0.0f, 1e-7f);
  EXPECT_NEAR(elbow->values[4 + 1], 0.0f, 1e-7f);
  EXPECT_NEAR(elbow->values[4 + 2], h, 1e-7f);
  EXPECT_NEAR(elbow->values[4 + 3], h, 1e-7f);
  EXPECT_EQ(std::vector<float>(elbow->values.begin(), elbow->values.begin() + 4),
            (std::vector<float>{0, 0, 0, 1}));

  const GlbMesh& arm = file.meshes[0];
  for (int f = 0; f < 3; ++f) {
    const auto expected = expectedSkinning(scene, scene.animations[0], f);
    const auto got = gltfSkinning(file, arm, anim, f);
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_LT((got[i] - expected[i]).norm(), 1e-5) << "frame " << f << " vertex " << i;
    }
  }
  // Frame 1 by hand: the elbow turns 90 degrees about z, so a vertex bound to it at
  // (0.7, 1.44, 0.05) goes to elbow + Rz(90) (0.2, 0.04, 0) = (0.46, 1.6, 0.05), one bound
  // to the wrist at (0.9, 1.44, 0.05) to (0.46, 1.8, 0.05); the shoulder's stay.
  const auto posed = gltfSkinning(file, arm, anim, 1);
  EXPECT_LT((posed[vertexOf(6, 0)] - Eigen::Vector3d(0.46, 1.6, 0.05)).norm(), 1e-6);
  EXPECT_LT((posed[vertexOf(8, 0)] - Eigen::Vector3d(0.46, 1.8, 0.05)).norm(), 1e-6);
  EXPECT_LT((posed[vertexOf(1, 2)] - arm.mesh.vertices[vertexOf(1, 2)].cast<double>()).norm(),
            1e-7);
  // Blend between shoulder and elbow (ring 4, weights 0.5 / 0.5).
  const Eigen::Vector3d v = arm.mesh.vertices[vertexOf(4, 0)].cast<double>();
  const Eigen::Vector3d e(0.5, 1.4, 0.05);
  const Eigen::Vector3d rotated =
      e + Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()) * (v - e);
  EXPECT_LT((posed[vertexOf(4, 0)] - 0.5 * (v + rotated)).norm(), 1e-6);
}

TEST(GlbSkin, PoseAnimationReproducesSkinningGltfFrame) { checkPoseAnimation(Frame::kGltf); }
TEST(GlbSkin, PoseAnimationReproducesSkinningCameraFrame) { checkPoseAnimation(Frame::kCamera); }

TEST(GlbSkin, QuaternionSignsStayOnOneHemisphere) {
  TempDir dir;
  GlbScene scene = armScene(Frame::kGltf);
  GlbAnimation spin;
  spin.name = "spin";
  spin.fps = 24;
  // The elbow about z: 200 deg (w < 0 as given), 170 deg, -170 deg (= 190 deg), 0.
  const float deg = static_cast<float>(kPi / 180);
  const std::vector<float> angles = {200 * deg, 170 * deg, -170 * deg, 0};
  spin.frameCount = static_cast<int>(angles.size());
  for (float a : angles) {
    spin.rotations.push_back({Vec3f::Zero(), Vec3f(0, 0, a), Vec3f(0.3f, 0, 0)});
  }
  scene.animations.push_back(spin);
  writeGlb(dir / "spin.glb", scene);
  const GlbSkinnedScene file = readGlbSkinned(dir / "spin.glb");
  ASSERT_EQ(file.animations.size(), 2u);
  EXPECT_EQ(file.animations[1].name, "spin");
  const GlbChannelData* elbow = findChannel(file.animations[1], 1, "rotation");
  ASSERT_NE(elbow, nullptr);
  EXPECT_EQ(elbow->times.back(), 3.0f / 24);
  ASSERT_EQ(elbow->values.size(), 16u);
  for (std::size_t f = 0; f < angles.size(); ++f) {
    const Eigen::Vector4f q = Eigen::Map<const Eigen::Vector4f>(&elbow->values[4 * f]);
    EXPECT_NEAR(q.norm(), 1.0f, 1e-6f);
    if (f == 0) {
      EXPECT_GE(q.w(), 0.0f);
    } else {
      EXPECT_GE(q.dot(Eigen::Map<const Eigen::Vector4f>(&elbow->values[4 * (f - 1)])), 0.0f) << f;
    }
    // Same rotation as given (either sign of a quaternion).
    const Eigen::Matrix3d given =
        Eigen::AngleAxisd(angles[f], Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Matrix3d stored =
        Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).toRotationMatrix();
    EXPECT_LT((stored - given).cwiseAbs().maxCoeff(), 1e-6) << f;
    EXPECT_NEAR(std::abs(q.z()), std::abs(std::sin(angles[f] / 2)), 1e-6f) << f;
  }
  // 200 deg: (0, 0, sin 100, cos 100) has w < 0, so the stored one is its negative.
  EXPECT_NEAR(elbow->values[2], -std::sin(100 * deg), 1e-6f);
  EXPECT_NEAR(elbow->values[3], -std::cos(100 * deg), 1e-6f);
  // Translation channel is present with the rest root position when none is given.
  const GlbChannelData* root = findChannel(file.animations[1], 0, "translation");
  ASSERT_NE(root, nullptr);
  EXPECT_EQ(Vec3f(Eigen::Map<const Vec3f>(&root->values[3])), scene.skin.restJoints[0]);
}

/// @brief A 5 x 5 cloth patch crossing x = 0 and y = 1 with per-frame motion.
std::vector<std::vector<Vec3f>> clothFrames(const TriMesh& base, int frames, int seed) {
  std::vector<std::vector<Vec3f>> out;
  for (int f = 0; f < frames; ++f) {
    std::vector<Vec3f> p = base.vertices;
    for (std::size_t i = 0; i < p.size(); ++i) {
      p[i] += Vec3f(0.03f * std::sin(0.7f * f + i + seed), 0.02f * std::cos(1.3f * f * i),
                    -0.05f * f + 0.001f * seed);
    }
    out.push_back(p);
  }
  return out;
}

TEST(GlbSkin, MorphTargetFramesReproducePositionsExactly) {
  TempDir dir;
  for (Frame frame : {Frame::kGltf, Frame::kCamera}) {
    GlbScene scene = armScene(frame);
    TriMesh cloth = makeQuad(Vec3f(0.1f, 0.9f, 0.2f), Vec3f(0, 0, 1), 0.5f, 4);
    scene.meshes.push_back({"cloth", cloth});
    GlbMorphTrack first{"cloth", clothFrames(cloth, 3, 0)};
    scene.animations[0].morphs.push_back(first);  // skeletal + cloth in one clip
    GlbAnimation wave;
    wave.name = "wave";
    wave.fps = 10;
    wave.frameCount = 5;
    wave.morphs.push_back({"cloth", clothFrames(cloth, 5, 7)});
    scene.animations.push_back(wave);
    writeGlb(dir / "cloth.glb", scene);

    const GlbSkinnedScene file = readGlbSkinned(dir / "cloth.glb");
    ASSERT_EQ(file.meshes.size(), 2u);
    const GlbMesh& base = file.meshes[1];
    EXPECT_EQ(base.name, "cloth");
    EXPECT_FALSE(base.isSkinned());
    EXPECT_EQ(base.mesh.vertices, cloth.vertices);
    EXPECT_TRUE(file.morphTargets[0].empty());
    const auto& targets = file.morphTargets[1];
    ASSERT_EQ(targets.size(), 8u);  // 3 frames of "raise", then 5 of "wave"
    for (std::size_t a = 0; a < 2; ++a) {
      const GlbMorphTrack& track = scene.animations[a].morphs[0];
      const std::size_t offset = a == 0 ? 0 : 3;
      for (std::size_t f = 0; f < track.frames.size(); ++f) {
        for (std::size_t i = 0; i < cloth.vertexCount(); ++i) {
          const Vec3f got = base.mesh.vertices[i] + targets[offset + f][i];
          EXPECT_EQ(got, track.frames[f][i]) << "animation " << a << " frame " << f << " vertex "
                                             << i << " delta " << targets[offset + f][i].x();
        }
      }
      // STEP weights: exactly target offset + f active at key f.
      const GlbAnimationData& anim = file.animations[a];
      const GlbChannelData* weights = nullptr;
      for (const GlbChannelData& c : anim.channels) {
        if (c.path == "weights") weights = &c;
      }
      ASSERT_NE(weights, nullptr);
      EXPECT_EQ(weights->interpolation, "STEP");
      EXPECT_EQ(weights->mesh, 1);
      EXPECT_EQ(weights->node, "cloth");
      EXPECT_EQ(weights->components, 8);
      ASSERT_EQ(weights->times.size(), track.frames.size());
      for (std::size_t f = 0; f < track.frames.size(); ++f) {
        EXPECT_FLOAT_EQ(weights->times[f], static_cast<float>(f / scene.animations[a].fps));
        for (std::size_t t = 0; t < 8; ++t) {
          EXPECT_EQ(weights->values[f * 8 + t], t == offset + f ? 1.0f : 0.0f);
        }
      }
    }
    const nlohmann::json j = glbJson(dir / "cloth.glb");
    EXPECT_EQ(j["meshes"][1]["weights"], nlohmann::json(std::vector<double>(8, 0.0)));
    EXPECT_EQ(j["meshes"][1]["primitives"][0]["targets"].size(), 8u);
    EXPECT_FALSE(j["meshes"][0]["primitives"][0].contains("targets"));
  }
}

TEST(GlbSkin, GltfFrameIsNotRotatedAndStoredInTheFile) {
  TempDir dir;
  writeGlb(dir / "gltf.glb", armScene(Frame::kGltf));
  writeGlb(dir / "camera.glb", armScene(Frame::kCamera));
  const nlohmann::json g = glbJson(dir / "gltf.glb"), c = glbJson(dir / "camera.glb");
  EXPECT_EQ(g["asset"]["extras"]["simulcap_frame"], "gltf");
  EXPECT_EQ(c["asset"]["extras"]["simulcap_frame"], "camera");
  // Positions: as given in kGltf, (x, -y, -z) in kCamera.
  const auto bounds = [](const nlohmann::json& j) {
    return j["accessors"][j["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<int>()];
  };
  Vec3f lo, hi;
  meshBounds(armScene(Frame::kGltf).meshes[0].mesh, lo, hi);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(bounds(g)["min"][k].get<float>(), lo[k]) << k;
    EXPECT_EQ(bounds(g)["max"][k].get<float>(), hi[k]) << k;
  }
  EXPECT_EQ(bounds(c)["min"], nlohmann::json::array({lo.x(), -hi.y(), -hi.z()}));
  EXPECT_EQ(bounds(c)["max"], nlohmann::json::array({hi.x(), -lo.y(), -lo.z()}));
  EXPECT_EQ(g["nodes"][1]["translation"][1].get<float>(), 1.4f);
  EXPECT_EQ(c["nodes"][1]["translation"][1].get<float>(), -1.4f);
  EXPECT_EQ(c["nodes"][1]["translation"][2].get<float>(), -0.05f);

  // Both read back to the scene's own values, identically.
  const GlbScene scene = armScene(Frame::kGltf);
  const GlbSkinnedScene a = readGlbSkinned(dir / "gltf.glb");
  const GlbSkinnedScene b = readGlbSkinned(dir / "camera.glb");
  EXPECT_EQ(a.meshes[0].mesh.vertices, scene.meshes[0].mesh.vertices);
  EXPECT_EQ(b.meshes[0].mesh.vertices, scene.meshes[0].mesh.vertices);
  EXPECT_EQ(readGlbMeshes(dir / "gltf.glb")[0].mesh.vertices, scene.meshes[0].mesh.vertices);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(a.skin.inverseBindMatrices[k], b.skin.inverseBindMatrices[k]);
    EXPECT_EQ(a.skin.restTransforms[k].translation, b.skin.restTransforms[k].translation);
  }
  ASSERT_EQ(a.animations[0].channels.size(), b.animations[0].channels.size());
  for (std::size_t i = 0; i < a.animations[0].channels.size(); ++i) {
    EXPECT_EQ(a.animations[0].channels[i].values, b.animations[0].channels[i].values) << i;
  }

  // A file without the flag is read as camera frame; an unknown flag is an error.
  std::string bytes = readBytes(dir / "gltf.glb");
  const std::size_t key = bytes.find("simulcap_frame");
  ASSERT_NE(key, std::string::npos);
  const std::size_t value = bytes.find("gltf", key);
  ASSERT_NE(value, std::string::npos);
  std::string unflagged = bytes;
  unflagged[key + 13] = 'X';  // "simulcap_framX"
  writeBytes(dir / "unflagged.glb", unflagged);
  const std::vector<GlbMesh> flipped = readGlbMeshes(dir / "unflagged.glb");
  EXPECT_EQ(flipped[0].mesh.vertices[0], toGltfFrame(scene.meshes[0].mesh.vertices[0]));
  bytes.replace(value, 4, "xxxx");
  writeBytes(dir / "unknown.glb", bytes);
  expectInputError([&] { readGlbSkinned(dir / "unknown.glb"); }, dir / "unknown.glb",
                   "unknown asset.extras.simulcap_frame 'xxxx'");
  expectInputError([&] { readGlbMeshes(dir / "unknown.glb"); }, dir / "unknown.glb",
                   "simulcap_frame");
}

/// @brief writeGlb(@p scene) throws std::invalid_argument containing @p message and
/// writes nothing.
void expectRejected(const GlbScene& scene, const std::string& message) {
  TempDir dir;
  try {
    writeGlb(dir / "bad.glb", scene);
    ADD_FAILURE() << "no std::invalid_argument, expected: " << message;
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(message), std::string::npos) << what;
    EXPECT_EQ(what.rfind("writeGlb: ", 0), 0u) << what;
  }
  EXPECT_FALSE(fs::exists(dir / "bad.glb"));
}

TEST(GlbSkin, RejectsBadSkinsAndAnimations) {
  GlbScene s = armScene(Frame::kGltf);
  s.meshes[0].weights[5] = {0.5f, 0.4f, 0, 0};
  expectRejected(s, "mesh 'arm' vertex 5: weights sum to 0.9");

  s = armScene(Frame::kGltf);
  s.meshes[0].weights[7] = {1.5f, -0.5f, 0, 0};
  expectRejected(s, "vertex 7: weight -0.5");

  s = armScene(Frame::kGltf);
  s.meshes[0].joints[3][2] = 3;
  expectRejected(s, "vertex 3: joint index 3 out of range (skin has 3 joints)");

  s = armScene(Frame::kGltf);
  s.meshes[0].joints.pop_back();
  expectRejected(s, "53 JOINTS_0 and 54 WEIGHTS_0 entries for 54 vertices");

  s = armScene(Frame::kGltf);
  s.skin.parents = {-1, 2, 0};
  expectRejected(s, "joint 1 'elbow' has parent 2: parents must precede their children");

  s = armScene(Frame::kGltf);
  s.skin.parents = {1, -1, 1};
  expectRejected(s, "must be the root");

  s = armScene(Frame::kGltf);
  s.skin.restJoints.pop_back();
  expectRejected(s, "3 joint names, 3 parents and 2 rest joints");

  s = armScene(Frame::kGltf);
  s.skin.jointNames[2] = "elbow";
  expectRejected(s, "duplicate joint name 'elbow'");

  s = armScene(Frame::kGltf);
  s.skin = GlbSkin{};
  expectRejected(s, "mesh 'arm' is skinned but the scene has no skin");

  s = armScene(Frame::kGltf);
  s.animations[0].rotations[2].pop_back();
  expectRejected(s, "animation 'raise' frame 2 has 2 joint rotations, the skin has 3 joints");

  s = armScene(Frame::kGltf);
  s.animations[0].frameCount = 4;
  expectRejected(s, "animation 'raise' has rotations for 3 frames, frameCount is 4");

  s = armScene(Frame::kGltf);
  s.animations[0].rootTranslations.pop_back();
  expectRejected(s, "root translations for 2 frames, frameCount is 3");

  s = armScene(Frame::kGltf);
  s.animations.push_back(s.animations[0]);
  expectRejected(s, "duplicate animation name 'raise'");

  s = armScene(Frame::kGltf);
  s.animations[0].fps = 0;
  expectRejected(s, "fps must be positive");

  s = armScene(Frame::kGltf);
  s.animations[0].name.clear();
  expectRejected(s, "an animation has no name");

  s = armScene(Frame::kGltf);
  s.animations[0].rotations.clear();
  s.animations[0].rootTranslations.clear();
  expectRejected(s, "animation 'raise' animates nothing");

  s = armScene(Frame::kGltf);
  TriMesh cloth = makeQuad(Vec3f(0, 1, 0), Vec3f(0, 0, 1), 0.5f, 2);
  s.meshes.push_back({"cloth", cloth});
  GlbScene base = s;
  s.animations[0].morphs.push_back({"coat", clothFrames(cloth, 3, 0)});
  expectRejected(s, "morph track for unknown mesh 'coat'");
  s = base;
  s.animations[0].morphs.push_back({"arm", {}});
  expectRejected(s, "morph track on skinned mesh 'arm'");
  s = base;
  s.animations[0].morphs.push_back({"cloth", clothFrames(cloth, 2, 0)});
  expectRejected(s, "morph track 'cloth' has 2 frames, frameCount is 3");
  s = base;
  s.animations[0].morphs.push_back({"cloth", clothFrames(cloth, 3, 0)});
  s.animations[0].morphs[0].frames[1].pop_back();
  expectRejected(s, "morph track 'cloth' frame 1 has 8 positions, the mesh has 9 vertices");
  s = base;
  s.animations[0].morphs.push_back({"cloth", clothFrames(cloth, 3, 0)});
  s.animations[0].morphs.push_back({"cloth", clothFrames(cloth, 3, 0)});
  expectRejected(s, "two morph tracks for mesh 'cloth'");
  s = base;
  s.skin = GlbSkin{};
  s.meshes.erase(s.meshes.begin());
  expectRejected(s, "joint rotations or root translations but the scene has no skin");
}

}  // namespace
}  // namespace simulcap
