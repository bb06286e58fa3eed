#pragma once
/// @file GlbIO.h
/// @brief glTF 2.0 binary (.glb) scenes through tinygltf: the animatable avatar
/// (`avatar.glb`) and the captured performance (`performance.glb`) that any viewer opens.
///
/// Frames. glTF is right-handed with +Y up and the viewer looking down -Z. A scene says
/// which frame its data is in (GlbScene::frame):
///  - Frame::kCamera (default): the OpenCV camera frame (x right, y down, z forward,
///    metres). writeGlb() rotates every position, normal, joint position, delta and
///    transform 180 degrees about x, (x, y, z) -> (x, -y, -z) (see toGltfFrame()); a
///    transform T becomes R T R with R = diag(1, -1, -1), an axis-angle or quaternion
///    vector part (x, y, z) becomes (x, -y, -z). A capture then stands upright and faces
///    the default glTF camera.
///  - Frame::kGltf: the data is written as given. The body model's own frame (y up, z
///    forward, x to the body's left; Skeleton.h) is glTF's convention already, so the
///    animatable avatar uses this.
/// The choice is stored in the file (asset.extras.simulcap_frame = "camera" | "gltf"); the
/// readers undo it, so every read value is in the frame the scene was written in. Files
/// without the flag are read as kCamera. A rotation keeps handedness, so triangle winding
/// is unchanged, and conjugating every transform by R commutes with the skinning rule.
///
/// Colours: glTF's COLOR_0 is linear RGB. Our 8-bit colours are sRGB, so they are decoded
/// to linear and stored as float VEC3; reading encodes back to sRGB and rounds, which
/// returns every 8-bit value exactly.
///
/// Skins (GlbSkin): one per scene. Each joint is a node named after it, children under
/// their parent, bind pose = rest pose: translation = rest offset from the parent (the
/// root's is its rest position), identity rotation. Inverse bind matrices are computed
/// (translation by minus the joint's bind position, accumulated along the chain exactly
/// as a viewer does, so IBM x bind global is exactly the identity). Skinned meshes carry
/// JOINTS_0 (uint16 x 4) and WEIGHTS_0 (float x 4); their nodes reference the skin and
/// keep an identity transform (viewers ignore a skinned mesh node's transform). The
/// skeleton root node is a scene root next to the mesh nodes.
///
/// Animations (GlbAnimation, several per scene, each named): key times f / fps for
/// f = 0..frameCount-1.
///  - Skeletal: per frame one axis-angle rotation per joint, relative to the parent in the
///    rest pose (as BodyPose), and a root translation added to the root's rest position
///    (SMPL's G_0 = [R_0 | J_0 + t]). Written as LINEAR samplers: a rotation channel for
///    every joint (identity if only translations are given; unit quaternions x, y, z, w
///    converted in double from the axis-angle; w >= 0 on the first frame, then each
///    frame's sign chosen on the same hemisphere as the previous one so slerp takes the
///    short way) and a translation channel for the root.
///  - Per-frame vertex animation of non-skinned surfaces (captured cloth, GlbMorphTrack):
///    one morph target per frame holding POSITION deltas from the mesh's base vertices,
///    and a STEP weights sampler on the mesh node that makes exactly target f active at
///    frame f (the others 0). The deltas are chosen so that base + delta gives each
///    frame's float position exactly (one float addition, as a viewer computes it).
///    Memory: 12 bytes per vertex per frame, e.g. a 5k-vertex garment over 300 frames is
///    18 MB of float deltas (plus frames x targets weights, 0.36 MB there); split long
///    captures into several files rather than many clips of one mesh. Several animations
///    that animate the same mesh share its target list (targets in animation order), and
///    each weights sampler addresses all of them. Some viewers cap the number of morph
///    targets per mesh.
///
/// Node order in the file: one node per mesh (in GlbScene::meshes order), then one per
/// joint (in GlbSkin order).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief One named mesh of a scene (e.g. "body", "upper", "lower"), optionally skinned.
struct GlbMesh {
  std::string name;
  TriMesh mesh;  ///< positions in the scene's frame; optional normals and sRGB colours
  /// @brief JOINTS_0: four skin joint indices per vertex; empty (not skinned) or one per
  /// vertex. Unused slots hold any valid index with weight 0.
  std::vector<std::array<std::uint16_t, 4>> joints{};
  /// @brief WEIGHTS_0: four non-negative weights per vertex summing to 1 (within 1e-4);
  /// empty exactly when joints is.
  std::vector<std::array<float, 4>> weights{};

  /// @brief True if the mesh has JOINTS_0 / WEIGHTS_0.
  bool isSkinned() const { return !joints.empty(); }
};

/// @brief The skeleton of a scene's skin (bind pose = rest pose, pure translations).
struct GlbSkin {
  std::vector<std::string> jointNames;  ///< unique, non-empty; the joint node names
  std::vector<int> parents;             ///< parents[0] == -1; 0 <= parents[k] < k otherwise
  std::vector<Vec3f> restJoints;        ///< rest joint positions in the meshes' frame

  /// @brief Number of joints (0: the scene has no skin).
  std::size_t jointCount() const { return jointNames.size(); }
};

/// @brief Per-frame vertex positions of one non-skinned mesh, written as morph targets.
struct GlbMorphTrack {
  std::string mesh;                        ///< name of a non-skinned mesh of the scene
  std::vector<std::vector<Vec3f>> frames;  ///< per frame every vertex position (scene frame)
};

/// @brief One named clip: skeletal motion of the skin and/or morph-target frames.
struct GlbAnimation {
  std::string name;    ///< unique in the scene, non-empty
  double fps = 30.0;   ///< key f is at time f / fps seconds
  int frameCount = 0;  ///< number of keys (>= 1)
  /// @brief [frame][joint] axis-angle rotation relative to the parent in the rest pose
  /// (radians; zero = rest); empty, or frameCount x skin jointCount.
  std::vector<std::vector<Vec3f>> rotations{};
  /// @brief [frame] root translation added to the root's rest position; empty (zero), or
  /// frameCount entries.
  std::vector<Vec3f> rootTranslations{};
  std::vector<GlbMorphTrack> morphs{};  ///< at most one track per mesh
};

/// @brief What one .glb file holds: named meshes (one node each, at the scene root), an
/// optional skin and animations.
struct GlbScene {
  /// @brief Frame of every position and transform of the scene (see the file comment).
  enum class Frame { kCamera, kGltf };
  Frame frame = Frame::kCamera;
  std::vector<GlbMesh> meshes;
  GlbSkin skin{};  ///< jointCount() == 0: no skin
  std::vector<GlbAnimation> animations{};
};

/// @brief The 180-degree rotation about x between our camera frame and glTF's frame
/// (its own inverse).
inline Vec3f toGltfFrame(const Vec3f& p) { return Vec3f(p.x(), -p.y(), -p.z()); }

/// @brief Writes @p scene as binary glTF atomically: per mesh one node, one triangle
/// primitive with POSITION (with min/max), NORMAL if present, COLOR_0 (linear float RGB)
/// if present, JOINTS_0/WEIGHTS_0 if skinned, morph targets if animated, uint32 indices,
/// and a shared double-sided vertex-colour material; then the skin's joint nodes and the
/// animations. Throws std::invalid_argument (message starting "writeGlb: ") for an empty
/// scene, an empty or invalid mesh, duplicate mesh, joint or animation names, a bad skin
/// (parents out of order, sizes differ, non-finite joints), skinning data of the wrong
/// size, a joint index out of range, weights negative or not summing to 1, skinned meshes
/// without a skin, and animations whose rotation / translation / morph frame counts do not
/// match frameCount, the joint count or the mesh's vertex count. Nothing is written then.
void writeGlb(const std::filesystem::path& path, const GlbScene& scene);

/// @brief Loads the meshes of a .glb back into scene-frame TriMeshes (the file's frame
/// flag undone), one per glTF mesh (its triangle primitives concatenated), in file order,
/// with JOINTS_0 / WEIGHTS_0 if every primitive has them. Node transforms, skins and
/// animations are not applied. Throws InputError naming the file when it is missing, not
/// a valid .glb, has an unknown frame flag, uses non-triangle primitives or holds
/// out-of-range data.
std::vector<GlbMesh> readGlbMeshes(const std::filesystem::path& path);

/// @brief A node's transform as stored (glTF TRS), converted back to the scene frame.
struct GlbNodeTransform {
  Vec3f translation = Vec3f::Zero();
  Eigen::Vector4f rotation = Eigen::Vector4f(0, 0, 0, 1);  ///< quaternion x, y, z, w
  Vec3f scale = Vec3f::Ones();
};

/// @brief A skin as stored, in the scene frame.
struct GlbSkinData {
  std::vector<std::string> jointNames;
  std::vector<int> parents;  ///< index into jointNames of the parent node, -1 for none
  std::vector<Eigen::Matrix4f> inverseBindMatrices;
  std::vector<GlbNodeTransform> restTransforms;  ///< each joint node's own TRS
};

/// @brief One animation channel with its sampler's keys, in the scene frame.
struct GlbChannelData {
  std::string path;           ///< "rotation", "translation", "scale" or "weights"
  std::string node;           ///< target node name
  int joint = -1;             ///< target skin joint, or -1
  int mesh = -1;              ///< target node's mesh (index into meshes), or -1
  std::string interpolation;  ///< "LINEAR", "STEP" or "CUBICSPLINE"
  std::vector<float> times;   ///< key times in seconds
  int components = 0;         ///< values per key: 4 (x, y, z, w), 3, or the target count
  std::vector<float> values;  ///< times.size() x components
};

/// @brief One animation as stored.
struct GlbAnimationData {
  std::string name;
  std::vector<GlbChannelData> channels;
};

/// @brief Everything readGlbSkinned() loads: meshes, skin, morph targets, animations.
struct GlbSkinnedScene {
  GlbScene::Frame frame = GlbScene::Frame::kCamera;
  std::vector<GlbMesh> meshes;  ///< as readGlbMeshes()
  /// @brief [mesh][target][vertex] POSITION deltas (scene frame); empty lists for meshes
  /// without targets.
  std::vector<std::vector<std::vector<Vec3f>>> morphTargets;
  GlbSkinData skin;  ///< empty when the file has no skin
  std::vector<GlbAnimationData> animations;
};

/// @brief Loads a .glb with its skin (joint names, parents, inverse bind matrices, joint
/// node TRS), skinning attributes, morph targets and animation channels (sampler times
/// and values), all converted back to the scene frame so that the glTF skinning rule
/// evaluated on them gives scene-frame positions. Throws InputError naming the file for
/// everything readGlbMeshes() rejects, more than one skin, JOINTS_0 indices outside the
/// skin, morph targets without POSITION or of the wrong size, channels or samplers
/// referring to missing nodes or accessors, and sampler value counts that do not match.
GlbSkinnedScene readGlbSkinned(const std::filesystem::path& path);

}  // namespace simulcap
