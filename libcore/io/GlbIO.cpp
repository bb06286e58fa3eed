#include "io/GlbIO.h"

// Debian's libtinygltf ships the implementation (and stb) in its shared library, so
// TINYGLTF_IMPLEMENTATION / STB_*_IMPLEMENTATION must not be defined here.
#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <set>
#include <stdexcept>

#include "base/Error.h"
#include "base/Files.h"

namespace simulcap {

namespace {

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

/// @brief Adds one mesh (converted to the glTF frame) and the node that shows it.
void addMesh(tinygltf::Model& model, GltfBuilder& builder, const GlbMesh& in) {
  const TriMesh& m = in.mesh;
  std::vector<Vec3f> positions(m.vertices.size());
  for (std::size_t i = 0; i < positions.size(); ++i) positions[i] = toGltfFrame(m.vertices[i]);

  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  prim.material = 0;
  prim.attributes["POSITION"] = builder.addVec3(positions, true);
  if (m.hasNormals()) {
    std::vector<Vec3f> normals(m.normals.size());
    for (std::size_t i = 0; i < normals.size(); ++i) normals[i] = toGltfFrame(m.normals[i]);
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
  prim.indices = builder.addIndices(m.faces);

  tinygltf::Mesh mesh;
  mesh.name = in.name;
  mesh.primitives.push_back(prim);
  model.meshes.push_back(mesh);

  tinygltf::Node node;
  node.name = in.name;
  node.mesh = static_cast<int>(model.meshes.size()) - 1;
  model.nodes.push_back(node);
  model.scenes[0].nodes.push_back(static_cast<int>(model.nodes.size()) - 1);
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

/// @brief Appends one triangle primitive to @p mesh (converted back to the camera frame).
void appendPrimitive(const tinygltf::Model& model, const tinygltf::Primitive& prim, TriMesh& mesh,
                     const std::filesystem::path& path, const std::string& what) {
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
    mesh.vertices.push_back(toGltfFrame(Vec3f(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2])));
  }
  // A merged mesh keeps normals / colours only if every primitive has them.
  const bool keepNormals = attr("NORMAL") >= 0 && (first == 0 || mesh.hasNormals());
  const bool keepColors = attr("COLOR_0") >= 0 && (first == 0 || mesh.hasColors());
  if (!keepNormals) mesh.normals.clear();
  if (!keepColors) mesh.colors.clear();
  if (keepNormals) {
    const std::vector<double> nrm =
        readAccessor(model, attr("NORMAL"), TINYGLTF_TYPE_VEC3, path, what + " NORMAL");
    if (nrm.size() != pos.size()) throw InputError(path, what + ": NORMAL count differs");
    for (std::size_t i = 0; i < n; ++i) {
      mesh.normals.push_back(toGltfFrame(Vec3f(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2])));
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

}  // namespace

void writeGlb(const std::filesystem::path& path, const GlbScene& scene) {
  if (scene.meshes.empty()) throw std::invalid_argument("writeGlb: scene has no mesh");
  std::set<std::string> names;
  for (const GlbMesh& m : scene.meshes) {
    const std::string problem = validateMesh(m.mesh);
    if (!problem.empty())
      throw std::invalid_argument("writeGlb: mesh '" + m.name + "': " + problem);
    if (m.mesh.vertices.empty() || m.mesh.faces.empty()) {
      throw std::invalid_argument("writeGlb: mesh '" + m.name + "' is empty");
    }
    if (!names.insert(m.name).second) {
      throw std::invalid_argument("writeGlb: duplicate mesh name '" + m.name + "'");
    }
  }

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "SimulCap-C++";
  model.scenes.resize(1);
  model.defaultScene = 0;
  model.materials.push_back(vertexColourMaterial());
  GltfBuilder builder(model);
  for (const GlbMesh& m : scene.meshes) addMesh(model, builder, m);
  // Extension point: skins, joint nodes and animations are added to `model` here.

  writeFileAtomic(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model, out, false, true) || !out.flush()) {
      throw std::runtime_error("cannot write glTF " + tmp.string());
    }
  });
}

std::vector<GlbMesh> readGlbMeshes(const std::filesystem::path& path) {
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

  std::vector<GlbMesh> meshes;
  for (const tinygltf::Mesh& gm : model.meshes) {
    GlbMesh out;
    out.name = gm.name;
    const std::string what = "mesh '" + gm.name + "'";
    for (const tinygltf::Primitive& prim : gm.primitives) {
      appendPrimitive(model, prim, out.mesh, path, what);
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

}  // namespace simulcap
