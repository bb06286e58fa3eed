#include "io/PlyIO.h"

#include <OpenMesh/Core/IO/IOManager.hh>

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>
#include <mutex>
#include <stdexcept>

#include "base/Error.h"
#include "base/Files.h"

namespace simulcap {

namespace {

namespace om = OpenMesh;

/// @brief Receives what OpenMesh's PLY reader parses and stores it in a flat TriMesh in
/// file order. Everything the reader may call is implemented; what we do not keep
/// (texture coordinates, status, edge/face attributes) is ignored.
class TriMeshImporter : public om::IO::BaseImporter {
 public:
  explicit TriMeshImporter(TriMesh& mesh) : mesh_(mesh) {}

  /// @brief First problem found while importing (empty if none).
  const std::string& error() const { return error_; }
  std::size_t headerVertices() const { return headerVertices_; }
  std::size_t headerFaces() const { return headerFaces_; }
  std::size_t facesRead() const { return facesRead_; }

  void reserve(unsigned int nV, unsigned int, unsigned int nF) override {
    headerVertices_ = nV;
    headerFaces_ = nF;
    mesh_.vertices.reserve(nV);
    mesh_.faces.reserve(nF);
  }

  om::VertexHandle add_vertex(const om::Vec3f& p) override {
    mesh_.vertices.emplace_back(p[0], p[1], p[2]);
    normals_.emplace_back(Vec3f::Zero());
    colors_.emplace_back(Rgb8::Zero());
    return om::VertexHandle(static_cast<int>(mesh_.vertices.size()) - 1);
  }
  om::VertexHandle add_vertex() override { return add_vertex(om::Vec3f(0, 0, 0)); }
  void set_point(om::VertexHandle vh, const om::Vec3f& p) override {
    if (valid(vh)) mesh_.vertices[vh.idx()] = Vec3f(p[0], p[1], p[2]);
  }
  void set_normal(om::VertexHandle vh, const om::Vec3f& n) override {
    if (valid(vh)) normals_[vh.idx()] = Vec3f(n[0], n[1], n[2]);
  }
  void set_normal(om::VertexHandle vh, const om::Vec3d& n) override {
    set_normal(vh, om::Vec3f(n));
  }
  void set_color(om::VertexHandle vh, const om::Vec3uc& c) override {
    if (valid(vh)) colors_[vh.idx()] = Rgb8(c[0], c[1], c[2]);
  }
  void set_color(om::VertexHandle vh, const om::Vec4uc& c) override {
    set_color(vh, om::Vec3uc(c[0], c[1], c[2]));
  }
  void set_color(om::VertexHandle vh, const om::Vec3f& c) override {
    set_color(vh, om::Vec3uc(unorm8(c[0]), unorm8(c[1]), unorm8(c[2])));
  }
  void set_color(om::VertexHandle vh, const om::Vec4f& c) override {
    set_color(vh, om::Vec3f(c[0], c[1], c[2]));
  }

  om::FaceHandle add_face(const VHandles& idx) override {
    const int face = static_cast<int>(facesRead_++);
    if (idx.size() < 3) {
      fail("face " + std::to_string(face) + " has " + std::to_string(idx.size()) +
           " vertices (at least 3 required)");
      return om::FaceHandle();
    }
    for (std::size_t i = 1; i + 1 < idx.size(); ++i) {  // fan triangulation
      mesh_.faces.emplace_back(idx[0].idx(), idx[i].idx(), idx[i + 1].idx());
    }
    return om::FaceHandle(face);
  }

  /// @brief Moves the per-vertex attributes that the file declared into the mesh.
  void finishMesh(bool hasNormals, bool hasColors) {
    if (hasNormals) mesh_.normals = std::move(normals_);
    if (hasColors) mesh_.colors = std::move(colors_);
  }

  // Halfedge-level, texture, status and edge/face attribute calls: not kept.
  om::HalfedgeHandle add_edge(om::VertexHandle, om::VertexHandle) override {
    fail("unexpected halfedge data");
    return om::HalfedgeHandle();
  }
  om::FaceHandle add_face(om::HalfedgeHandle) override {
    fail("unexpected halfedge data");
    return om::FaceHandle();
  }
  void add_face_texcoords(om::FaceHandle, om::VertexHandle,
                          const std::vector<om::Vec2f>&) override {}
  void add_face_texcoords(om::FaceHandle, om::VertexHandle,
                          const std::vector<om::Vec3f>&) override {}
  void set_face_texindex(om::FaceHandle, int) override {}
  void set_halfedge(om::VertexHandle, om::HalfedgeHandle) override {}
  void set_texcoord(om::VertexHandle, const om::Vec2f&) override {}
  void set_texcoord(om::VertexHandle, const om::Vec3f&) override {}
  void set_texcoord(om::HalfedgeHandle, const om::Vec2f&) override {}
  void set_texcoord(om::HalfedgeHandle, const om::Vec3f&) override {}
  void set_status(om::VertexHandle, const om::Attributes::StatusInfo&) override {}
  void set_status(om::HalfedgeHandle, const om::Attributes::StatusInfo&) override {}
  void set_status(om::EdgeHandle, const om::Attributes::StatusInfo&) override {}
  void set_status(om::FaceHandle, const om::Attributes::StatusInfo&) override {}
  void set_next(om::HalfedgeHandle, om::HalfedgeHandle) override {}
  void set_face(om::HalfedgeHandle, om::FaceHandle) override {}
  void request_face_texcoords2D() override {}
  void set_color(om::EdgeHandle, const om::Vec3uc&) override {}
  void set_color(om::EdgeHandle, const om::Vec4uc&) override {}
  void set_color(om::EdgeHandle, const om::Vec3f&) override {}
  void set_color(om::EdgeHandle, const om::Vec4f&) override {}
  void set_normal(om::FaceHandle, const om::Vec3f&) override {}
  void set_normal(om::FaceHandle, const om::Vec3d&) override {}
  void set_color(om::FaceHandle, const om::Vec3uc&) override {}
  void set_color(om::FaceHandle, const om::Vec4uc&) override {}
  void set_color(om::FaceHandle, const om::Vec3f&) override {}
  void set_color(om::FaceHandle, const om::Vec4f&) override {}
  void add_texture_information(int, std::string) override {}

  size_t n_vertices() const override { return mesh_.vertices.size(); }
  size_t n_faces() const override { return facesRead_; }
  size_t n_edges() const override { return 0; }

 private:
  bool valid(om::VertexHandle vh) const {
    return vh.idx() >= 0 && static_cast<std::size_t>(vh.idx()) < mesh_.vertices.size();
  }
  void fail(const std::string& problem) {
    if (error_.empty()) error_ = problem;
  }
  static unsigned char unorm8(float v) {
    return static_cast<unsigned char>(std::min(1.f, std::max(0.f, v)) * 255.f + 0.5f);
  }

  TriMesh& mesh_;
  std::vector<Vec3f> normals_;
  std::vector<Rgb8> colors_;
  std::string error_;
  std::size_t headerVertices_ = 0, headerFaces_ = 0, facesRead_ = 0;
};

/// @brief Presents a TriMesh to OpenMesh's PLY writer (vertex handles are array indices).
class TriMeshExporter : public om::IO::BaseExporter {
 public:
  explicit TriMeshExporter(const TriMesh& mesh) : mesh_(mesh) {}

  om::Vec3f point(om::VertexHandle vh) const override { return om3(mesh_.vertices[vh.idx()]); }
  om::Vec3d pointd(om::VertexHandle vh) const override { return om::Vec3d(point(vh)); }
  bool is_point_double() const override { return false; }
  om::Vec3f normal(om::VertexHandle vh) const override {
    return mesh_.hasNormals() ? om3(mesh_.normals[vh.idx()]) : om::Vec3f(0, 0, 0);
  }
  om::Vec3d normald(om::VertexHandle vh) const override { return om::Vec3d(normal(vh)); }
  bool is_normal_double() const override { return false; }
  om::Vec3uc color(om::VertexHandle vh) const override {
    if (!mesh_.hasColors()) return om::Vec3uc(0, 0, 0);
    const Rgb8& c = mesh_.colors[vh.idx()];
    return om::Vec3uc(c[0], c[1], c[2]);
  }
  om::Vec4uc colorA(om::VertexHandle vh) const override {
    const om::Vec3uc c = color(vh);
    return om::Vec4uc(c[0], c[1], c[2], 255);
  }
  om::Vec3ui colori(om::VertexHandle vh) const override { return om::Vec3ui(color(vh)); }
  om::Vec4ui colorAi(om::VertexHandle vh) const override { return om::Vec4ui(colorA(vh)); }
  om::Vec3f colorf(om::VertexHandle vh) const override { return om::Vec3f(color(vh)) / 255.f; }
  om::Vec4f colorAf(om::VertexHandle vh) const override { return om::Vec4f(colorA(vh)) / 255.f; }
  om::Vec2f texcoord(om::VertexHandle) const override { return om::Vec2f(0, 0); }
  om::Vec2f texcoord(om::HalfedgeHandle) const override { return om::Vec2f(0, 0); }
  om::Attributes::StatusInfo status(om::VertexHandle) const override { return {}; }

  unsigned int get_vhandles(om::FaceHandle fh, std::vector<om::VertexHandle>& vh) const override {
    const Vec3i& f = mesh_.faces[fh.idx()];
    vh = {om::VertexHandle(f[0]), om::VertexHandle(f[1]), om::VertexHandle(f[2])};
    return 3;
  }
  om::HalfedgeHandle getHeh(om::FaceHandle, om::VertexHandle) const override {
    return om::HalfedgeHandle();
  }
  unsigned int get_face_texcoords(std::vector<om::Vec2f>&) const override { return 0; }

  om::Vec3f normal(om::FaceHandle) const override { return om::Vec3f(0, 0, 0); }
  om::Vec3d normald(om::FaceHandle) const override { return om::Vec3d(0, 0, 0); }
  om::Vec3uc color(om::FaceHandle) const override { return om::Vec3uc(0, 0, 0); }
  om::Vec4uc colorA(om::FaceHandle) const override { return om::Vec4uc(0, 0, 0, 255); }
  om::Vec3ui colori(om::FaceHandle) const override { return om::Vec3ui(0, 0, 0); }
  om::Vec4ui colorAi(om::FaceHandle) const override { return om::Vec4ui(0, 0, 0, 255); }
  om::Vec3f colorf(om::FaceHandle) const override { return om::Vec3f(0, 0, 0); }
  om::Vec4f colorAf(om::FaceHandle) const override { return om::Vec4f(0, 0, 0, 1); }
  om::Attributes::StatusInfo status(om::FaceHandle) const override { return {}; }
  om::Vec3uc color(om::EdgeHandle) const override { return om::Vec3uc(0, 0, 0); }
  om::Vec4uc colorA(om::EdgeHandle) const override { return om::Vec4uc(0, 0, 0, 255); }
  om::Vec3ui colori(om::EdgeHandle) const override { return om::Vec3ui(0, 0, 0); }
  om::Vec4ui colorAi(om::EdgeHandle) const override { return om::Vec4ui(0, 0, 0, 255); }
  om::Vec3f colorf(om::EdgeHandle) const override { return om::Vec3f(0, 0, 0); }
  om::Vec4f colorAf(om::EdgeHandle) const override { return om::Vec4f(0, 0, 0, 1); }
  om::Attributes::StatusInfo status(om::EdgeHandle) const override { return {}; }
  om::Attributes::StatusInfo status(om::HalfedgeHandle) const override { return {}; }
  int get_halfedge_id(om::VertexHandle) override { return -1; }
  int get_halfedge_id(om::FaceHandle) override { return -1; }
  int get_next_halfedge_id(om::HalfedgeHandle) override { return -1; }
  int get_to_vertex_id(om::HalfedgeHandle) override { return -1; }
  int get_face_id(om::HalfedgeHandle) override { return -1; }

  /// The writer lists custom properties from the kernel: ours is empty.
  const om::BaseKernel* kernel() override { return &noProperties_; }
  size_t n_vertices() const override { return mesh_.vertices.size(); }
  size_t n_faces() const override { return mesh_.faces.size(); }
  size_t n_edges() const override { return 0; }
  bool is_triangle_mesh() const override { return true; }
  bool has_vertex_normals() const override { return mesh_.hasNormals(); }
  bool has_vertex_colors() const override { return mesh_.hasColors(); }

 private:
  static om::Vec3f om3(const Vec3f& v) { return om::Vec3f(v.x(), v.y(), v.z()); }

  const TriMesh& mesh_;
  om::BaseKernel noProperties_;
};

/// @brief OpenMesh's PLY reader and writer are process-wide singletons with mutable state:
/// calls through them are serialized.
std::mutex& openMeshIoMutex() {
  static std::mutex m;
  return m;
}

/// @brief Throws InputError unless the file starts with the "ply" magic line.
void requirePlyMagic(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<char, 4> magic{};
  in.read(magic.data(), magic.size());
  const bool ok =
      in && std::memcmp(magic.data(), "ply", 3) == 0 && (magic[3] == '\n' || magic[3] == '\r');
  if (!ok) throw InputError(path, "not a PLY file (no \"ply\" magic line)");
}

}  // namespace

TriMesh readPly(const std::filesystem::path& path) {
  requireFile(path, "PLY mesh");
  requirePlyMagic(path);
  TriMesh mesh;
  TriMeshImporter importer(mesh);
  om::IO::Options options = om::IO::Options::VertexNormal | om::IO::Options::VertexColor;
  std::ifstream in(path, std::ios::binary);
  bool ok = false;
  {
    std::lock_guard<std::mutex> lock(openMeshIoMutex());
    ok = om::IO::IOManager().read(in, "ply", importer, options);
  }
  // OpenMesh stops at the end of the data without complaint in several cases (a failed
  // ASCII number, a short face list): the stream state and the counts catch them.
  const bool counts = mesh.vertices.size() == importer.headerVertices() &&
                      importer.facesRead() == importer.headerFaces();
  if (!counts) {
    throw InputError(path, "truncated PLY (read " + std::to_string(mesh.vertices.size()) + " of " +
                               std::to_string(importer.headerVertices()) + " vertices, " +
                               std::to_string(importer.facesRead()) + " of " +
                               std::to_string(importer.headerFaces()) + " faces)");
  }
  if (!ok || in.fail()) {
    throw InputError(path, "truncated or malformed PLY (a value could not be read)");
  }
  if (!importer.error().empty()) throw InputError(path, importer.error());
  importer.finishMesh(options.vertex_has_normal(), options.vertex_has_color());
  std::string problem = validateMesh(mesh);
  for (std::size_t i = 0; problem.empty() && i < mesh.normals.size(); ++i) {
    if (!mesh.normals[i].allFinite()) problem = "normal " + std::to_string(i) + " is not finite";
  }
  if (!problem.empty()) throw InputError(path, problem);
  return mesh;
}

void writePly(const std::filesystem::path& path, const TriMesh& mesh) {
  const std::string problem = validateMesh(mesh);
  if (!problem.empty()) throw std::invalid_argument("writePly: " + problem);
  TriMeshExporter exporter(mesh);
  om::IO::Options options = om::IO::Options::Binary | om::IO::Options::LSB;
  if (mesh.hasNormals()) options += om::IO::Options::VertexNormal;
  if (mesh.hasColors()) options += om::IO::Options::VertexColor;
  writeFileAtomic(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    bool ok = false;
    {
      std::lock_guard<std::mutex> lock(openMeshIoMutex());
      ok = om::IO::IOManager().write(out, "ply", exporter, options);
    }
    if (!ok || !out.flush()) {
      throw std::runtime_error("cannot write PLY " + tmp.string());
    }
  });
}

}  // namespace simulcap
