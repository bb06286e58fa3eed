#pragma once
/// @file GlbIO.h
/// @brief glTF 2.0 binary (.glb) scenes through tinygltf: the animatable avatar
/// (`avatar.glb`) and the captured performance (`performance.glb`) that any viewer opens.
///
/// Coordinate convention: our data lives in the OpenCV camera frame (x right, y down,
/// z forward, metres); glTF is right-handed with +Y up and the viewer looking down -Z.
/// writeGlb() rotates every position and normal 180 degrees about x, (x, y, z) ->
/// (x, -y, -z) (see toGltfFrame()), so a capture stands upright and faces the default
/// glTF camera; readGlbMeshes() applies the same rotation again (it is its own inverse).
/// A rotation keeps handedness, so triangle winding is unchanged. Transforms that a later
/// skin or animation stores (inverse bind matrices, joint rotations) must be converted
/// the same way: T_gltf = R * T * R with R = diag(1, -1, -1).
///
/// Colours: glTF's COLOR_0 is linear RGB. Our 8-bit colours are sRGB, so they are decoded
/// to linear and stored as float VEC3; reading encodes back to sRGB and rounds, which
/// returns every 8-bit value exactly.
///
/// Extension points (not implemented yet; the body-model issue adds them): a GlbSkin
/// (joint nodes with names, parents and rest transforms, inverse bind matrices, per-vertex
/// JOINTS_0 / WEIGHTS_0 on the skinned meshes) and GlbAnimation channels (per-frame joint
/// rotations and root translation as samplers; per-frame garment shapes as morph targets
/// or as one mesh per frame switched by node visibility/scale). The writer builds the
/// model through one accessor helper, so those become extra accessors, nodes and
/// animation samplers in the same binary buffer.

#include <filesystem>
#include <string>
#include <vector>

#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief One named static mesh of a scene (e.g. "body", "upper", "lower").
struct GlbMesh {
  std::string name;
  TriMesh mesh;  ///< camera-frame positions; optional normals and sRGB colours
  // Extension point: skinning data (joint indices and weights per vertex) goes here.
};

/// @brief What one .glb file holds: for now a set of static meshes, one node each, all
/// at the scene root.
struct GlbScene {
  std::vector<GlbMesh> meshes;
  // Extension points: `GlbSkin skin;` (skeleton + inverse bind matrices) and
  // `std::vector<GlbAnimation> animations;` (per-frame joint rotations, morph weights).
};

/// @brief The 180-degree rotation about x between our camera frame and glTF's frame
/// (its own inverse).
inline Vec3f toGltfFrame(const Vec3f& p) { return Vec3f(p.x(), -p.y(), -p.z()); }

/// @brief Writes @p scene as binary glTF atomically: per mesh one node, one triangle
/// primitive with POSITION (with min/max), NORMAL if present, COLOR_0 (linear float RGB)
/// if present, uint32 indices, and a shared double-sided vertex-colour material.
/// Throws std::invalid_argument for an empty scene, an empty or invalid mesh, or duplicate
/// mesh names.
void writeGlb(const std::filesystem::path& path, const GlbScene& scene);

/// @brief Loads the meshes of a .glb back into camera-frame TriMeshes, one per glTF mesh
/// (its triangle primitives concatenated), in file order. Node transforms are not applied
/// (the files this module writes have none). Throws InputError naming the file when it is
/// missing, not a valid .glb, uses non-triangle primitives or holds out-of-range data.
std::vector<GlbMesh> readGlbMeshes(const std::filesystem::path& path);

}  // namespace simulcap
