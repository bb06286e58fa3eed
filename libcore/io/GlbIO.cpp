#include "io/GlbIO.h"

// Debian's libtinygltf ships the implementation (and stb) in its shared library, so
// TINYGLTF_IMPLEMENTATION / STB_*_IMPLEMENTATION must not be defined here.
#include <tiny_gltf.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>

#include "base/Error.h"
#include "base/Files.h"

namespace simulcap {

namespace {

// ---- frames ----------------------------------------------------------------------

constexpr const char* kFrameKey = "simulcap_frame";

const char* frameName(GlbScene::Frame frame) {
  return frame == GlbScene::Frame::kGltf ? "gltf" : "camera";
}

/// @brief Conversion between a scene's frame and glTF's: the identity, or the rotation
/// R = diag(1, -1, -1) (its own inverse, so the same map reads and writes).
struct FrameMap {
  bool flip;

  explicit FrameMap(GlbScene::Frame frame) : flip(frame == GlbScene::Frame::kCamera) {}
  Vec3f vec(const Vec3f& v) const { return flip ? toGltfFrame(v) : v; }
  /// @brief Quaternion (x, y, z, w) of R q R: the vector part is rotated.
  Eigen::Vector4f quat(const Eigen::Vector4f& q) const {
    return flip ? Eigen::Vector4f(q.x(), -q.y(), -q.z(), q.w()) : q;
  }
  /// @brief R M R for a 4x4 transform (exact: only signs change).
  Eigen::Matrix4f mat(const Eigen::Matrix4f& m) const {
    if (!flip) return m;
    const Eigen::Vector4f s(1, -1, -1, 1);
    return s.asDiagonal() * m * s.asDiagonal();
  }
};

// ---- colour encoding -------------------------------------------------------------

double srgbToLinear(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

double linearToSrgb(double l) {
  return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
}

/// @brief Linear value of each 8-bit sRGB level.
const std::array<float, 256>& srgbDecodeTable() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = static_cast<float>(srgbToLinear(i / 255.0));
    return t;
  }();
  return table;
}

std::uint8_t linearToSrgb8(double l) {
  const double s = linearToSrgb(std::min(1.0, std::max(0.0, l)));
  return static_cast<std::uint8_t>(std::lround(s * 255.0));
}

// ---- writing ---------------------------------------------------------------------

/// @brief Appends data to the model's single binary buffer, one 4-byte aligned
/// bufferView and accessor per array. Skins (inverse bind matrices, JOINTS_0/WEIGHTS_0)
/// and animation samplers (key times, rotations) are further calls of add().
class GltfBuilder {
 public:
  explicit GltfBuilder(tinygltf::Model& model) : model_(model) { model_.buffers.resize(1); }

  /// @brief New accessor over @p count elements of @p bytes bytes in total.
  int add(const void* data, std::size_t bytes, std::size_t count, int componentType, int type,
          int target, bool normalized = false) {
    std::vector<unsigned char>& buf = model_.buffers[0].data;
    buf.resize((buf.size() + 3) / 4 * 4, 0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = buf.size();
    view.byteLength = bytes;
    view.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    buf.insert(buf.end(), p, p + bytes);
    model_.bufferViews.push_back(view);

    tinygltf::Accessor acc;
    acc.bufferView = static_cast<int>(model_.bufferViews.size()) - 1;
    acc.componentType = componentType;
    acc.type = type;
    acc.count = count;
    acc.normalized = normalized;
    model_.accessors.push_back(acc);
    return static_cast<int>(model_.accessors.size()) - 1;
  }

  /// @brief Float VEC3 vertex attribute; with @p bounds it records min/max (POSITION).
  int addVec3(const std::vector<Vec3f>& v, bool bounds = false) {
    const int index =
        add(v.data(), v.size() * sizeof(Vec3f), v.size(), TINYGLTF_COMPONENT_TYPE_FLOAT,
            TINYGLTF_TYPE_VEC3, TINYGLTF_TARGET_ARRAY_BUFFER);
    if (bounds) {
      Vec3f lo = v.front(), hi = v.front();
      for (const Vec3f& p : v) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      model_.accessors[index].minValues = {lo.x(), lo.y(), lo.z()};
      model_.accessors[index].maxValues = {hi.x(), hi.y(), hi.z()};
    }
    return index;
  }

  /// @brief uint32 triangle indices.
  int addIndices(const std::vector<Vec3i>& faces) {
    std::vector<std::uint32_t> idx;
    idx.reserve(faces.size() * 3);
    for (const Vec3i& f : faces) {
      for (int k = 0; k < 3; ++k) idx.push_back(static_cast<std::uint32_t>(f[k]));
    }
    return add(idx.data(), idx.size() * sizeof(std::uint32_t), idx.size(),
               TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR,
               TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  }

  /// @brief Float data of @p count elements of type @p type that is not a vertex
  /// attribute (inverse bind matrices, animation samplers): no buffer view target.
  int addFloats(const std::vector<float>& v, std::size_t count, int type) {
    return add(v.data(), v.size() * sizeof(float), count, TINYGLTF_COMPONENT_TYPE_FLOAT, type, 0);
  }

 private:
  tinygltf::Model& model_;
};

/// @brief The one material of our files: white base colour times COLOR_0, matte,
/// double-sided (garments are open surfaces seen from both sides).
tinygltf::Material vertexColourMaterial() {
  tinygltf::Material m;
  m.name = "vertex_colour";
  m.pbrMetallicRoughness.baseColorFactor = {1.0, 1.0, 1.0, 1.0};
  m.pbrMetallicRoughness.metallicFactor = 0.0;
  m.pbrMetallicRoughness.roughnessFactor = 1.0;
  m.doubleSided = true;
  return m;
}

[[noreturn]] void invalid(const std::string& problem) {
  throw std::invalid_argument("writeGlb: " + problem);
}

bool finite(const Vec3f& v) { return v.allFinite(); }

std::string quoted(const std::string& s) { return "'" + s + "'"; }

void validateSkin(const GlbSkin& skin) {
  const std::size_t n = skin.jointCount();
  if (skin.parents.size() != n || skin.restJoints.size() != n) {
    invalid("skin has " + std::to_string(n) + " joint names, " +
            std::to_string(skin.parents.size()) + " parents and " +
            std::to_string(skin.restJoints.size()) + " rest joints");
  }
  if (n > 65536) invalid("skin has more than 65536 joints (JOINTS_0 is uint16)");
  std::set<std::string> names;
  for (std::size_t k = 0; k < n; ++k) {
    const std::string& name = skin.jointNames[k];
    if (name.empty()) invalid("skin joint " + std::to_string(k) + " has no name");
    if (!names.insert(name).second) invalid("duplicate joint name " + quoted(name));
    const int p = skin.parents[k];
    if (k == 0 && p != -1) {
      invalid("skin joint 0 " + quoted(name) + " must be the root (parent -1), has parent " +
              std::to_string(p));
    }
    if (k > 0 && (p < 0 || p >= static_cast<int>(k))) {
      invalid("skin joint " + std::to_string(k) + " " + quoted(name) + " has parent " +
              std::to_string(p) + ": parents must precede their children (0 <= parent < " +
              std::to_string(k) + ")");
    }
    if (!finite(skin.restJoints[k])) {
      invalid("skin joint " + quoted(name) + " has a non-finite rest position");
    }
  }
}

void validateSkinning(const GlbMesh& m, std::size_t jointCount) {
  const std::string what = "mesh " + quoted(m.name);
  if (m.joints.empty() && m.weights.empty()) return;
  const std::size_t n = m.mesh.vertexCount();
  if (m.joints.size() != n || m.weights.size() != n) {
    invalid(what + " has " + std::to_string(m.joints.size()) + " JOINTS_0 and " +
            std::to_string(m.weights.size()) + " WEIGHTS_0 entries for " + std::to_string(n) +
            " vertices");
  }
  if (jointCount == 0) invalid(what + " is skinned but the scene has no skin");
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0;
    for (int c = 0; c < 4; ++c) {
      if (m.joints[i][c] >= jointCount) {
        invalid(what + " vertex " + std::to_string(i) + ": joint index " +
                std::to_string(m.joints[i][c]) + " out of range (skin has " +
                std::to_string(jointCount) + " joints)");
      }
      const float w = m.weights[i][c];
      if (!std::isfinite(w) || w < 0) {
        invalid(what + " vertex " + std::to_string(i) + ": weight " + std::to_string(w) +
                " is negative or not finite");
      }
      sum += w;
    }
    if (std::abs(sum - 1.0) > 1e-4) {
      invalid(what + " vertex " + std::to_string(i) + ": weights sum to " + std::to_string(sum) +
              ", not 1");
    }
  }
}

void validateAnimation(const GlbAnimation& a, const GlbScene& scene) {
  const std::string what = "animation " + quoted(a.name);
  if (a.name.empty()) invalid("an animation has no name");
  if (!std::isfinite(a.fps) || a.fps <= 0) invalid(what + ": fps must be positive");
  if (a.frameCount < 1) invalid(what + ": frameCount must be at least 1");
  const std::size_t frames = static_cast<std::size_t>(a.frameCount);
  const std::size_t joints = scene.skin.jointCount();
  if (a.rotations.empty() && a.rootTranslations.empty() && a.morphs.empty()) {
    invalid(what + " animates nothing");
  }
  if ((!a.rotations.empty() || !a.rootTranslations.empty()) && joints == 0) {
    invalid(what + " has joint rotations or root translations but the scene has no skin");
  }
  if (!a.rotations.empty()) {
    if (a.rotations.size() != frames) {
      invalid(what + " has rotations for " + std::to_string(a.rotations.size()) +
              " frames, frameCount is " + std::to_string(frames));
    }
    for (std::size_t f = 0; f < frames; ++f) {
      if (a.rotations[f].size() != joints) {
        invalid(what + " frame " + std::to_string(f) + " has " +
                std::to_string(a.rotations[f].size()) + " joint rotations, the skin has " +
                std::to_string(joints) + " joints");
      }
      for (const Vec3f& r : a.rotations[f]) {
        if (!finite(r)) invalid(what + " frame " + std::to_string(f) + ": non-finite rotation");
      }
    }
  }
  if (!a.rootTranslations.empty()) {
    if (a.rootTranslations.size() != frames) {
      invalid(what + " has root translations for " + std::to_string(a.rootTranslations.size()) +
              " frames, frameCount is " + std::to_string(frames));
    }
    for (const Vec3f& t : a.rootTranslations) {
      if (!finite(t)) invalid(what + ": non-finite root translation");
    }
  }
  std::set<std::string> tracked;
  for (const GlbMorphTrack& t : a.morphs) {
    const auto it = std::find_if(scene.meshes.begin(), scene.meshes.end(),
                                 [&](const GlbMesh& m) { return m.name == t.mesh; });
    if (it == scene.meshes.end())
      invalid(what + ": morph track for unknown mesh " + quoted(t.mesh));
    if (it->isSkinned()) {
      invalid(what + ": morph track on skinned mesh " + quoted(t.mesh) + " is not supported");
    }
    if (!tracked.insert(t.mesh).second) {
      invalid(what + " has two morph tracks for mesh " + quoted(t.mesh));
    }
    if (t.frames.size() != frames) {
      invalid(what + ": morph track " + quoted(t.mesh) + " has " + std::to_string(t.frames.size()) +
              " frames, frameCount is " + std::to_string(frames));
    }
    for (std::size_t f = 0; f < frames; ++f) {
      if (t.frames[f].size() != it->mesh.vertexCount()) {
        invalid(what + ": morph track " + quoted(t.mesh) + " frame " + std::to_string(f) + " has " +
                std::to_string(t.frames[f].size()) + " positions, the mesh has " +
                std::to_string(it->mesh.vertexCount()) + " vertices");
      }
      for (const Vec3f& p : t.frames[f]) {
        if (!finite(p)) {
          invalid(what + ": morph track " + quoted(t.mesh) + " frame " + std::to_string(f) +
                  " has a non-finite position");
        }
      }
    }
  }
}

void validateScene(const GlbScene& scene) {
  if (scene.meshes.empty()) invalid("scene has no mesh");
  validateSkin(scene.skin);
  std::set<std::string> names;
  for (const GlbMesh& m : scene.meshes) {
    const std::string problem = validateMesh(m.mesh);
    if (!problem.empty()) invalid("mesh " + quoted(m.name) + ": " + problem);
    if (m.mesh.vertices.empty() || m.mesh.faces.empty()) {
      invalid("mesh " + quoted(m.name) + " is empty");
    }
    if (!names.insert(m.name).second) invalid("duplicate mesh name " + quoted(m.name));
    validateSkinning(m, scene.skin.jointCount());
  }
  std::set<std::string> animations;
  for (const GlbAnimation& a : scene.animations) {
    validateAnimation(a, scene);
    if (!animations.insert(a.name).second) invalid("duplicate animation name " + quoted(a.name));
  }
}

/// @brief The float delta d with base + d == target exactly (one float addition, as a
/// viewer applies a morph target of weight 1); the rounded difference almost always is,
/// otherwise a neighbour a few ulps away. Falls back to the rounded difference.
float exactDelta(float base, float target) {
  const float d = target - base;
  if (base + d == target) return d;
  float up = d, down = d;
  for (int i = 0; i < 8; ++i) {
    up = std::nextafter(up, std::numeric_limits<float>::infinity());
    if (base + up == target) return up;
    down = std::nextafter(down, -std::numeric_limits<float>::infinity());
    if (base + down == target) return down;
  }
  return d;
}

/// @brief Unit quaternion (x, y, z, w) of an axis-angle vector, in double.
Eigen::Vector4d axisAngleToQuaternion(const Vec3f& axisAngle) {
  const Eigen::Vector3d v = axisAngle.cast<double>();
  const double angle = v.norm();
  // sin(angle / 2) / angle, by its series near zero.
  const double s = angle < 1e-6 ? 0.5 - angle * angle / 48.0 : std::sin(0.5 * angle) / angle;
  Eigen::Vector4d q(s * v.x(), s * v.y(), s * v.z(), std::cos(0.5 * angle));
  return q / q.norm();
}

/// @brief Morph targets of one mesh: per animation that animates it, where its frames
/// start in the mesh's target list.
struct MorphLayout {
  int targetCount = 0;
  std::map<std::size_t, int> firstTarget;  ///< animation index -> first target
};

const GlbMorphTrack* findTrack(const GlbAnimation& a, const std::string& mesh) {
  for (const GlbMorphTrack& t : a.morphs) {
    if (t.mesh == mesh) return &t;
  }
  return nullptr;
}

/// @brief Adds one mesh (converted to the glTF frame) with its skinning attributes and
/// morph targets, and the node that shows it.
void addMesh(tinygltf::Model& model, GltfBuilder& builder, const GlbScene& scene,
             std::size_t meshIndex, const FrameMap& map, const MorphLayout& morph) {
  const GlbMesh& in = scene.meshes[meshIndex];
  const TriMesh& m = in.mesh;
  std::vector<Vec3f> positions(m.vertices.size());
  for (std::size_t i = 0; i < positions.size(); ++i) positions[i] = map.vec(m.vertices[i]);

  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  prim.material = 0;
  prim.attributes["POSITION"] = builder.addVec3(positions, true);
  if (m.hasNormals()) {
    std::vector<Vec3f> normals(m.normals.size());
    for (std::size_t i = 0; i < normals.size(); ++i) normals[i] = map.vec(m.normals[i]);
    prim.attributes["NORMAL"] = builder.addVec3(normals);
  }
  if (m.hasColors()) {
    const auto& lut = srgbDecodeTable();
    std::vector<Vec3f> linear(m.colors.size());
    for (std::size_t i = 0; i < linear.size(); ++i) {
      linear[i] = Vec3f(lut[m.colors[i][0]], lut[m.colors[i][1]], lut[m.colors[i][2]]);
    }
    prim.attributes["COLOR_0"] = builder.addVec3(linear);
  }
  if (in.isSkinned()) {
    const std::size_t n = in.joints.size();
    prim.attributes["JOINTS_0"] = builder.add(in.joints.data(), n * sizeof(in.joints[0]), n,
                                              TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                                              TINYGLTF_TYPE_VEC4, TINYGLTF_TARGET_ARRAY_BUFFER);
    prim.attributes["WEIGHTS_0"] =
        builder.add(in.weights.data(), n * sizeof(in.weights[0]), n, TINYGLTF_COMPONENT_TYPE_FLOAT,
                    TINYGLTF_TYPE_VEC4, TINYGLTF_TARGET_ARRAY_BUFFER);
  }
  prim.indices = builder.addIndices(m.faces);

  tinygltf::Mesh mesh;
  mesh.name = in.name;
  if (morph.targetCount > 0) {
    std::vector<Vec3f> delta(positions.size());
    for (const auto& entry : morph.firstTarget) {  // in animation order
      const GlbMorphTrack* track = findTrack(scene.animations[entry.first], in.name);
      for (const std::vector<Vec3f>& frame : track->frames) {
        for (std::size_t i = 0; i < delta.size(); ++i) {
          const Vec3f target = map.vec(frame[i]);
          for (int c = 0; c < 3; ++c) delta[i][c] = exactDelta(positions[i][c], target[c]);
        }
        prim.targets.push_back({{"POSITION", builder.addVec3(delta, true)}});
      }
    }
    mesh.weights.assign(static_cast<std::size_t>(morph.targetCount), 0.0);
  }
  mesh.primitives.push_back(prim);
  model.meshes.push_back(mesh);

  tinygltf::Node node;  // identity transform (a skinned mesh node's is ignored anyway)
  node.name = in.name;
  node.mesh = static_cast<int>(model.meshes.size()) - 1;
  if (in.isSkinned()) node.skin = 0;
  model.nodes.push_back(node);
  model.scenes[0].nodes.push_back(static_cast<int>(model.nodes.size()) - 1);
}

/// @brief Adds the joint nodes (from node @p firstNode on), the skin and its inverse bind
/// matrices; returns each joint's rest translation relative to its parent (glTF frame).
std::vector<Vec3f> addSkin(tinygltf::Model& model, GltfBuilder& builder, const GlbSkin& skin,
                           const FrameMap& map) {
  const std::size_t n = skin.jointCount();
  const int firstNode = static_cast<int>(model.nodes.size());
  std::vector<Vec3f> offsets(n), bind(n);
  std::vector<float> ibm;
  ibm.reserve(16 * n);
  for (std::size_t k = 0; k < n; ++k) {
    const int p = skin.parents[k];
    const Vec3f joint = map.vec(skin.restJoints[k]);
    offsets[k] = p < 0 ? joint : Vec3f(joint - map.vec(skin.restJoints[p]));
    // Bind global as a viewer accumulates it (parent translation + local translation), so
    // that IBM x bind is exactly the identity.
    bind[k] = p < 0 ? offsets[k] : Vec3f(bind[p] + offsets[k]);
    const Eigen::Matrix4f inv = [&] {
      Eigen::Matrix4f t = Eigen::Matrix4f::Identity();
      t.block<3, 1>(0, 3) = -bind[k];
      return t;
    }();
    ibm.insert(ibm.end(), inv.data(), inv.data() + 16);  // column-major, as glTF

    tinygltf::Node node;
    node.name = skin.jointNames[k];
    node.translation = {offsets[k].x(), offsets[k].y(), offsets[k].z()};
    model.nodes.push_back(node);
    if (p >= 0) model.nodes[firstNode + p].children.push_back(firstNode + static_cast<int>(k));
  }
  tinygltf::Skin s;
  s.name = "skin";
  s.skeleton = firstNode;
  for (std::size_t k = 0; k < n; ++k) s.joints.push_back(firstNode + static_cast<int>(k));
  s.inverseBindMatrices = builder.addFloats(ibm, n, TINYGLTF_TYPE_MAT4);
  model.skins.push_back(s);
  model.scenes[0].nodes.push_back(firstNode);
  return offsets;
}

void addChannel(tinygltf::Animation& anim, int input, int output, int node, const std::string& path,
                const std::string& interpolation) {
  tinygltf::AnimationSampler sampler;
  sampler.input = input;
  sampler.output = output;
  sampler.interpolation = interpolation;
  anim.samplers.push_back(sampler);
  tinygltf::AnimationChannel channel;
  channel.sampler = static_cast<int>(anim.samplers.size()) - 1;
  channel.target_node = node;
  channel.target_path = path;
  anim.channels.push_back(channel);
}

void addAnimation(tinygltf::Model& model, GltfBuilder& builder, const GlbScene& scene,
                  std::size_t index, const FrameMap& map, const std::vector<Vec3f>& offsets,
                  const std::vector<MorphLayout>& morphs) {
  const GlbAnimation& a = scene.animations[index];
  const std::size_t frames = static_cast<std::size_t>(a.frameCount);
  tinygltf::Animation anim;
  anim.name = a.name;

  std::vector<float> times(frames);
  for (std::size_t f = 0; f < frames; ++f) times[f] = static_cast<float>(f / a.fps);
  const int input = builder.addFloats(times, frames, TINYGLTF_TYPE_SCALAR);
  model.accessors[input].minValues = {times.front()};
  model.accessors[input].maxValues = {times.back()};

  const std::size_t joints = scene.skin.jointCount();
  const int firstJointNode = static_cast<int>(scene.meshes.size());
  if (!a.rotations.empty() || !a.rootTranslations.empty()) {
    std::vector<float> values(4 * frames);
    for (std::size_t k = 0; k < joints; ++k) {
      Eigen::Vector4d previous(0, 0, 0, 1);
      for (std::size_t f = 0; f < frames; ++f) {
        Eigen::Vector4d q = a.rotations.empty() ? Eigen::Vector4d(0, 0, 0, 1)
                                                : axisAngleToQuaternion(a.rotations[f][k]);
        if (f == 0 ? q.w() < 0 : q.dot(previous) < 0) q = -q;  // same hemisphere
        previous = q;
        const Eigen::Vector4f stored = map.quat(q.cast<float>());
        for (int c = 0; c < 4; ++c) values[4 * f + c] = stored[c];
      }
      addChannel(anim, input, builder.addFloats(values, frames, TINYGLTF_TYPE_VEC4),
                 firstJointNode + static_cast<int>(k), "rotation", "LINEAR");
    }
    std::vector<float> root(3 * frames);
    for (std::size_t f = 0; f < frames; ++f) {
      const Vec3f t = a.rootTranslations.empty()
                          ? Vec3f(offsets[0])
                          : Vec3f(offsets[0] + map.vec(a.rootTranslations[f]));
      for (int c = 0; c < 3; ++c) root[3 * f + c] = t[c];
    }
    addChannel(anim, input, builder.addFloats(root, frames, TINYGLTF_TYPE_VEC3), firstJointNode,
               "translation", "LINEAR");
  }

  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    const auto it = morphs[m].firstTarget.find(index);
    if (it == morphs[m].firstTarget.end()) continue;
    const std::size_t targets = static_cast<std::size_t>(morphs[m].targetCount);
    std::vector<float> weights(frames * targets, 0.0f);
    for (std::size_t f = 0; f < frames; ++f) weights[f * targets + it->second + f] = 1.0f;
    addChannel(anim, input, builder.addFloats(weights, frames * targets, TINYGLTF_TYPE_SCALAR),
               static_cast<int>(m), "weights", "STEP");
  }
  model.animations.push_back(anim);
}

// ---- reading ---------------------------------------------------------------------

/// @brief Reads accessor @p index as count x components doubles (normalized integers
/// mapped to [0, 1]), after checking that it lies inside its buffer.
std::vector<double> readAccessor(const tinygltf::Model& model, int index, int wantType,
                                 const std::filesystem::path& path, const std::string& what) {
  auto bad = [&](const std::string& problem) { return InputError(path, what + ": " + problem); };
  if (index < 0 || index >= static_cast<int>(model.accessors.size())) throw bad("no accessor");
  const tinygltf::Accessor& acc = model.accessors[index];
  if (acc.sparse.isSparse) throw bad("sparse accessors are not supported");
  if (acc.type != wantType) throw bad("unexpected accessor type");
  if (acc.bufferView < 0 || acc.bufferView >= static_cast<int>(model.bufferViews.size())) {
    throw bad("accessor without buffer view");
  }
  const tinygltf::BufferView& view = model.bufferViews[acc.bufferView];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(model.buffers.size())) {
    throw bad("buffer view without buffer");
  }
  const std::vector<unsigned char>& buf = model.buffers[view.buffer].data;
  const int comps = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(acc.type));
  const int size = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(acc.componentType));
  const int stride = acc.ByteStride(view);
  if (comps <= 0 || size <= 0 || stride <= 0) throw bad("invalid accessor layout");
  const std::size_t begin = view.byteOffset + acc.byteOffset;
  const std::size_t elem = static_cast<std::size_t>(comps) * size;
  if (acc.count > 0 && (view.byteOffset + view.byteLength > buf.size() ||
                        acc.byteOffset + (acc.count - 1) * stride + elem > view.byteLength)) {
    throw bad("accessor reaches past the end of its buffer");
  }

  std::vector<double> out(acc.count * comps);
  for (std::size_t i = 0; i < acc.count; ++i) {
    const unsigned char* p = buf.data() + begin + i * stride;
    for (int c = 0; c < comps; ++c, p += size) {
      double& v = out[i * comps + c];
      switch (acc.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
          float f;
          std::memcpy(&f, p, 4);
          v = f;
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
          v = p[0] / (acc.normalized ? 255.0 : 1.0);
          break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
          std::uint16_t s;
          std::memcpy(&s, p, 2);
          v = s / (acc.normalized ? 65535.0 : 1.0);
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
          std::uint32_t u;
          std::memcpy(&u, p, 4);
          v = u;
          break;
        }
        default:
          throw bad("unsupported component type " + std::to_string(acc.componentType));
      }
    }
  }
  return out;
}

/// @brief Appends one triangle primitive to @p out (converted back to the scene frame),
/// with JOINTS_0 / WEIGHTS_0 and, if @p morph is given, its morph targets' deltas.
void appendPrimitive(const tinygltf::Model& model, const tinygltf::Primitive& prim, GlbMesh& out,
                     std::vector<std::vector<Vec3f>>* morph, const FrameMap& map,
                     const std::filesystem::path& path, const std::string& what) {
  TriMesh& mesh = out.mesh;
  if (prim.mode != -1 && prim.mode != TINYGLTF_MODE_TRIANGLES) {
    throw InputError(path, what + ": only triangle primitives are supported (mode " +
                               std::to_string(prim.mode) + ")");
  }
  auto attr = [&](const char* name) {
    const auto it = prim.attributes.find(name);
    return it == prim.attributes.end() ? -1 : it->second;
  };
  if (attr("POSITION") < 0) throw InputError(path, what + ": primitive without POSITION");
  const std::vector<double> pos =
      readAccessor(model, attr("POSITION"), TINYGLTF_TYPE_VEC3, path, what + " POSITION");
  const std::size_t n = pos.size() / 3, first = mesh.vertices.size();
  for (std::size_t i = 0; i < n; ++i) {
    mesh.vertices.push_back(map.vec(Vec3f(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2])));
  }
  // A merged mesh keeps normals / colours / skinning only if every primitive has them.
  const bool keepNormals = attr("NORMAL") >= 0 && (first == 0 || mesh.hasNormals());
  const bool keepColors = attr("COLOR_0") >= 0 && (first == 0 || mesh.hasColors());
  const bool keepSkin =
      attr("JOINTS_0") >= 0 && attr("WEIGHTS_0") >= 0 && (first == 0 || out.isSkinned());
  if (!keepNormals) mesh.normals.clear();
  if (!keepColors) mesh.colors.clear();
  if (!keepSkin) {
    out.joints.clear();
    out.weights.clear();
  }
  if (keepNormals) {
    const std::vector<double> nrm =
        readAccessor(model, attr("NORMAL"), TINYGLTF_TYPE_VEC3, path, what + " NORMAL");
    if (nrm.size() != pos.size()) throw InputError(path, what + ": NORMAL count differs");
    for (std::size_t i = 0; i < n; ++i) {
      mesh.normals.push_back(map.vec(Vec3f(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2])));
    }
  }
  if (keepColors) {
    const int index = attr("COLOR_0");
    const bool rgba = index < static_cast<int>(model.accessors.size()) &&
                      model.accessors[index].type == TINYGLTF_TYPE_VEC4;
    const int comps = rgba ? 4 : 3;
    const std::vector<double> col = readAccessor(
        model, index, rgba ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3, path, what + " COLOR_0");
    if (col.size() / comps != n) throw InputError(path, what + ": COLOR_0 count differs");
    for (std::size_t i = 0; i < n; ++i) {
      const double* c = &col[comps * i];
      mesh.colors.emplace_back(linearToSrgb8(c[0]), linearToSrgb8(c[1]), linearToSrgb8(c[2]));
    }
  }
  if (keepSkin) {
    const int ji = attr("JOINTS_0");
    if (ji < static_cast<int>(model.accessors.size()) && model.accessors[ji].normalized) {
      throw InputError(path, what + ": JOINTS_0 must not be normalized");
    }
    const std::vector<double> j =
        readAccessor(model, ji, TINYGLTF_TYPE_VEC4, path, what + " JOINTS_0");
    const std::vector<double> w =
        readAccessor(model, attr("WEIGHTS_0"), TINYGLTF_TYPE_VEC4, path, what + " WEIGHTS_0");
    if (j.size() != 4 * n || w.size() != 4 * n) {
      throw InputError(path, what + ": JOINTS_0 / WEIGHTS_0 count differs from POSITION");
    }
    for (std::size_t i = 0; i < n; ++i) {
      std::array<std::uint16_t, 4> ji4{};
      std::array<float, 4> wi4{};
      for (int c = 0; c < 4; ++c) {
        const double jv = j[4 * i + c], wv = w[4 * i + c];
        if (jv > 65535) {
          throw InputError(path, what + ": JOINTS_0 index " +
                                     std::to_string(static_cast<long>(jv)) + " too large");
        }
        if (!std::isfinite(wv) || wv < 0) {
          throw InputError(path, what + ": WEIGHTS_0 of vertex " + std::to_string(first + i) +
                                     " is negative or not finite");
        }
        ji4[c] = static_cast<std::uint16_t>(jv);
        wi4[c] = static_cast<float>(wv);
      }
      out.joints.push_back(ji4);
      out.weights.push_back(wi4);
    }
  }
  if (morph) {
    if (first > 0 && morph->size() != prim.targets.size()) {
      throw InputError(path, what + ": primitives have different morph target counts");
    }
    morph->resize(prim.targets.size());
    for (std::size_t t = 0; t < prim.targets.size(); ++t) {
      const auto it = prim.targets[t].find("POSITION");
      if (it == prim.targets[t].end()) {
        throw InputError(path, what + ": morph target " + std::to_string(t) + " without POSITION");
      }
      const std::vector<double> d =
          readAccessor(model, it->second, TINYGLTF_TYPE_VEC3, path,
                       what + " morph target " + std::to_string(t) + " POSITION");
      if (d.size() != pos.size()) {
        throw InputError(
            path, what + ": morph target " + std::to_string(t) + " has a different vertex count");
      }
      for (std::size_t i = 0; i < n; ++i) {
        (*morph)[t].push_back(map.vec(Vec3f(d[3 * i], d[3 * i + 1], d[3 * i + 2])));
      }
    }
  }
  std::vector<double> idx;
  if (prim.indices >= 0) {
    idx = readAccessor(model, prim.indices, TINYGLTF_TYPE_SCALAR, path, what + " indices");
  } else {
    for (std::size_t i = 0; i < n; ++i) idx.push_back(static_cast<double>(i));
  }
  if (idx.size() % 3 != 0) throw InputError(path, what + ": index count is not a multiple of 3");
  for (std::size_t i = 0; i < idx.size(); i += 3) {
    Vec3i f;
    for (int k = 0; k < 3; ++k) {
      if (idx[i + k] >= static_cast<double>(n)) {
        throw InputError(path, what + ": index " + std::to_string(static_cast<long>(idx[i + k])) +
                                   " out of range (" + std::to_string(n) + " vertices)");
      }
      f[k] = static_cast<int>(first + static_cast<std::size_t>(idx[i + k]));
    }
    mesh.faces.push_back(f);
  }
}

/// @brief Parses a .glb after checking that it exists and has the binary magic.
tinygltf::Model loadModel(const std::filesystem::path& path) {
  requireFile(path, "glTF binary");
  {
    std::ifstream in(path, std::ios::binary);
    char magic[4] = {};
    in.read(magic, 4);
    if (!in || std::memcmp(magic, "glTF", 4) != 0) {
      throw InputError(path, "not a binary glTF file (no \"glTF\" magic)");
    }
  }
  tinygltf::Model model;
  std::string err, warn;
  tinygltf::TinyGLTF loader;
  bool ok = false;
  try {
    ok = loader.LoadBinaryFromFile(&model, &err, &warn, path.string());
  } catch (const std::exception& e) {
    err = e.what();
  }
  if (!ok) throw InputError(path, "corrupt glTF binary (" + err + ")");
  return model;
}

/// @brief The frame flag of asset.extras (kCamera when absent).
GlbScene::Frame readFrame(const tinygltf::Model& model, const std::filesystem::path& path) {
  const tinygltf::Value& extras = model.asset.extras;
  if (!extras.IsObject() || !extras.Has(kFrameKey)) return GlbScene::Frame::kCamera;
  const tinygltf::Value& v = extras.Get(kFrameKey);
  const std::string name = v.IsString() ? v.Get<std::string>() : std::string();
  if (name == "camera") return GlbScene::Frame::kCamera;
  if (name == "gltf") return GlbScene::Frame::kGltf;
  throw InputError(path, std::string("unknown asset.extras.") + kFrameKey + " '" + name +
                             "' (expected \"camera\" or \"gltf\")");
}

std::vector<GlbMesh> readMeshes(const tinygltf::Model& model, const FrameMap& map,
                                std::vector<std::vector<std::vector<Vec3f>>>* morphs,
                                const std::filesystem::path& path) {
  std::vector<GlbMesh> meshes;
  if (morphs) morphs->assign(model.meshes.size(), {});
  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    const tinygltf::Mesh& gm = model.meshes[m];
    GlbMesh out;
    out.name = gm.name;
    const std::string what = "mesh '" + gm.name + "'";
    for (const tinygltf::Primitive& prim : gm.primitives) {
      appendPrimitive(model, prim, out, morphs ? &(*morphs)[m] : nullptr, map, path, what);
    }
    std::string problem = validateMesh(out.mesh);
    for (std::size_t i = 0; problem.empty() && i < out.mesh.normals.size(); ++i) {
      if (!out.mesh.normals[i].allFinite())
        problem = "normal " + std::to_string(i) + " is not finite";
    }
    if (!problem.empty()) throw InputError(path, what + ": " + problem);
    meshes.push_back(std::move(out));
  }
  return meshes;
}

std::vector<float> toFloats(const std::vector<double>& v) {
  return std::vector<float>(v.begin(), v.end());
}

GlbSkinData readSkin(const tinygltf::Model& model, const FrameMap& map,
                     const std::filesystem::path& path) {
  GlbSkinData out;
  if (model.skins.empty()) return out;
  if (model.skins.size() > 1) {
    throw InputError(
        path, "holds " + std::to_string(model.skins.size()) + " skins; only one is supported");
  }
  const tinygltf::Skin& skin = model.skins[0];
  const int nodeCount = static_cast<int>(model.nodes.size());
  std::vector<int> parentNode(model.nodes.size(), -1);
  for (int i = 0; i < nodeCount; ++i) {
    for (int c : model.nodes[i].children) {
      if (c < 0 || c >= nodeCount) throw InputError(path, "node child index out of range");
      parentNode[c] = i;
    }
  }
  std::map<int, int> jointOfNode;
  for (std::size_t k = 0; k < skin.joints.size(); ++k) {
    const int node = skin.joints[k];
    if (node < 0 || node >= nodeCount) throw InputError(path, "skin joint node out of range");
    jointOfNode[node] = static_cast<int>(k);
  }
  for (int node : skin.joints) {
    const tinygltf::Node& n = model.nodes[node];
    const std::string what = "joint node '" + n.name + "'";
    if (!n.matrix.empty()) throw InputError(path, what + ": matrix transforms are not supported");
    if ((!n.translation.empty() && n.translation.size() != 3) ||
        (!n.rotation.empty() && n.rotation.size() != 4) ||
        (!n.scale.empty() && n.scale.size() != 3)) {
      throw InputError(path, what + ": malformed TRS");
    }
    GlbNodeTransform t;
    if (!n.translation.empty()) {
      t.translation = map.vec(Vec3f(n.translation[0], n.translation[1], n.translation[2]));
    }
    if (!n.rotation.empty()) {
      t.rotation =
          map.quat(Eigen::Vector4f(n.rotation[0], n.rotation[1], n.rotation[2], n.rotation[3]));
    }
    if (!n.scale.empty()) t.scale = Vec3f(n.scale[0], n.scale[1], n.scale[2]);
    const auto parent = jointOfNode.find(parentNode[node]);
    out.jointNames.push_back(n.name);
    out.parents.push_back(parent == jointOfNode.end() ? -1 : parent->second);
    out.restTransforms.push_back(t);
  }
  if (skin.inverseBindMatrices < 0) {
    out.inverseBindMatrices.assign(skin.joints.size(), Eigen::Matrix4f::Identity());
  } else {
    const std::vector<double> m = readAccessor(model, skin.inverseBindMatrices, TINYGLTF_TYPE_MAT4,
                                               path, "inverse bind matrices");
    if (m.size() != 16 * skin.joints.size()) {
      throw InputError(path, "inverse bind matrix count differs from the joint count");
    }
    for (std::size_t k = 0; k < skin.joints.size(); ++k) {
      Eigen::Matrix4f ibm;
      for (int i = 0; i < 16; ++i) ibm.data()[i] = static_cast<float>(m[16 * k + i]);
      out.inverseBindMatrices.push_back(map.mat(ibm));
    }
  }
  return out;
}

std::vector<GlbAnimationData> readAnimations(const tinygltf::Model& model, const FrameMap& map,
                                             const std::filesystem::path& path) {
  std::map<int, int> jointOfNode;
  if (!model.skins.empty()) {
    for (std::size_t k = 0; k < model.skins[0].joints.size(); ++k) {
      jointOfNode[model.skins[0].joints[k]] = static_cast<int>(k);
    }
  }
  std::vector<GlbAnimationData> out;
  for (const tinygltf::Animation& a : model.animations) {
    GlbAnimationData anim;
    anim.name = a.name;
    for (std::size_t c = 0; c < a.channels.size(); ++c) {
      const tinygltf::AnimationChannel& ch = a.channels[c];
      const std::string what = "animation '" + a.name + "' channel " + std::to_string(c);
      if (ch.sampler < 0 || ch.sampler >= static_cast<int>(a.samplers.size())) {
        throw InputError(path, what + ": sampler index out of range");
      }
      if (ch.target_node < 0 || ch.target_node >= static_cast<int>(model.nodes.size())) {
        throw InputError(path, what + ": target node out of range");
      }
      const tinygltf::AnimationSampler& s = a.samplers[ch.sampler];
      const tinygltf::Node& node = model.nodes[ch.target_node];
      GlbChannelData d;
      d.path = ch.target_path;
      d.node = node.name;
      const auto joint = jointOfNode.find(ch.target_node);
      d.joint = joint == jointOfNode.end() ? -1 : joint->second;
      d.mesh = node.mesh;
      d.interpolation = s.interpolation;
      d.times = toFloats(readAccessor(model, s.input, TINYGLTF_TYPE_SCALAR, path, what + " input"));
      int type = TINYGLTF_TYPE_VEC3;
      if (d.path == "rotation") {
        type = TINYGLTF_TYPE_VEC4;
        d.components = 4;
      } else if (d.path == "translation" || d.path == "scale") {
        d.components = 3;
      } else if (d.path == "weights") {
        type = TINYGLTF_TYPE_SCALAR;
        if (node.mesh < 0 || node.mesh >= static_cast<int>(model.meshes.size()) ||
            model.meshes[node.mesh].primitives.empty()) {
          throw InputError(path, what + ": weights channel on a node without a mesh");
        }
        d.components = static_cast<int>(model.meshes[node.mesh].primitives[0].targets.size());
      } else {
        throw InputError(path, what + ": unknown target path '" + d.path + "'");
      }
      d.values = toFloats(readAccessor(model, s.output, type, path, what + " output"));
      const std::size_t perKey =
          static_cast<std::size_t>(d.components) * (d.interpolation == "CUBICSPLINE" ? 3 : 1);
      if (d.values.size() != d.times.size() * perKey) {
        throw InputError(path, what + ": " + std::to_string(d.values.size()) + " values for " +
                                   std::to_string(d.times.size()) + " keys of " +
                                   std::to_string(perKey));
      }
      if (d.path == "rotation" || d.path == "translation") {
        const int k = d.components;
        for (std::size_t i = 0; i + k <= d.values.size(); i += k) {
          if (k == 4) {
            Eigen::Map<Eigen::Vector4f> q(&d.values[i]);
            q = map.quat(Eigen::Vector4f(q));
          } else {
            Eigen::Map<Vec3f> t(&d.values[i]);
            t = map.vec(Vec3f(t));
          }
        }
      }
      anim.channels.push_back(std::move(d));
    }
    out.push_back(std::move(anim));
  }
  return out;
}

}  // namespace

void writeGlb(const std::filesystem::path& path, const GlbScene& scene) {
  validateScene(scene);
  const FrameMap map(scene.frame);

  // Morph target layout: per mesh, its tracks' frames in animation order.
  std::vector<MorphLayout> morphs(scene.meshes.size());
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    for (std::size_t a = 0; a < scene.animations.size(); ++a) {
      if (findTrack(scene.animations[a], scene.meshes[m].name)) {
        morphs[m].firstTarget[a] = morphs[m].targetCount;
        morphs[m].targetCount += scene.animations[a].frameCount;
      }
    }
  }

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "SimulCap-C++";
  tinygltf::Value::Object extras;
  extras[kFrameKey] = tinygltf::Value(std::string(frameName(scene.frame)));
  model.asset.extras = tinygltf::Value(extras);
  model.scenes.resize(1);
  model.defaultScene = 0;
  model.materials.push_back(vertexColourMaterial());
  GltfBuilder builder(model);
  for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
    addMesh(model, builder, scene, m, map, morphs[m]);
  }
  std::vector<Vec3f> offsets;
  if (scene.skin.jointCount() > 0) offsets = addSkin(model, builder, scene.skin, map);
  for (std::size_t a = 0; a < scene.animations.size(); ++a) {
    addAnimation(model, builder, scene, a, map, offsets, morphs);
  }

  writeFileAtomic(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model, out, false, true) || !out.flush()) {
      throw std::runtime_error("cannot write glTF " + tmp.string());
    }
  });
}

std::vector<GlbMesh> readGlbMeshes(const std::filesystem::path& path) {
  const tinygltf::Model model = loadModel(path);
  return readMeshes(model, FrameMap(readFrame(model, path)), nullptr, path);
}

GlbSkinnedScene readGlbSkinned(const std::filesystem::path& path) {
  const tinygltf::Model model = loadModel(path);
  GlbSkinnedScene out;
  out.frame = readFrame(model, path);
  const FrameMap map(out.frame);
  out.meshes = readMeshes(model, map, &out.morphTargets, path);
  out.skin = readSkin(model, map, path);
  const std::size_t joints = out.skin.jointNames.size();
  for (const GlbMesh& m : out.meshes) {
    if (m.isSkinned() && joints == 0) {
      throw InputError(path, "mesh '" + m.name + "' has JOINTS_0 but the file has no skin");
    }
    for (std::size_t i = 0; i < m.joints.size(); ++i) {
      for (std::uint16_t j : m.joints[i]) {
        if (j >= joints) {
          throw InputError(path, "mesh '" + m.name + "' vertex " + std::to_string(i) +
                                     ": joint index " + std::to_string(j) +
                                     " out of range (skin has " + std::to_string(joints) +
                                     " joints)");
        }
      }
    }
  }
  out.animations = readAnimations(model, map, path);
  return out;
}

}  // namespace simulcap
