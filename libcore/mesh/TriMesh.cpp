#include "mesh/TriMesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdint>
#include <cmath>
#include <limits>

namespace simulcap {

void computeVertexNormals(TriMesh& mesh) {
  mesh.normals.assign(mesh.vertices.size(), Vec3f::Zero());
  for (const Vec3i& f : mesh.faces) {
    const Vec3f& a = mesh.vertices[f[0]];
    const Vec3f n = (mesh.vertices[f[1]] - a).cross(mesh.vertices[f[2]] - a);  // 2 * area
    for (int k = 0; k < 3; ++k) mesh.normals[f[k]] += n;
  }
  for (Vec3f& n : mesh.normals) {
    const float len = n.norm();
    n = len > 0 ? Vec3f(n / len) : Vec3f::Zero();
  }
}

std::string validateMesh(const TriMesh& mesh) {
  const int n = static_cast<int>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) return "vertex " + std::to_string(i) + " is not finite";
  }
  for (std::size_t i = 0; i < mesh.faces.size(); ++i) {
    const Vec3i& f = mesh.faces[i];
    for (int k = 0; k < 3; ++k) {
      if (f[k] < 0 || f[k] >= n) {
        return "face " + std::to_string(i) + " refers to vertex " + std::to_string(f[k]) + " of " +
               std::to_string(n);
      }
    }
  }
  if (!mesh.normals.empty() && mesh.normals.size() != mesh.vertices.size()) {
    return "normal count differs from vertex count";
  }
  if (!mesh.colors.empty() && mesh.colors.size() != mesh.vertices.size()) {
    return "colour count differs from vertex count";
  }
  return {};
}

void meshBounds(const TriMesh& mesh, Vec3f& min, Vec3f& max) {
  min = Vec3f::Constant(std::numeric_limits<float>::max());
  max = Vec3f::Constant(std::numeric_limits<float>::lowest());
  for (const Vec3f& v : mesh.vertices) {
    min = min.cwiseMin(v);
    max = max.cwiseMax(v);
  }
}

TriMesh makeUvSphere(const Vec3f& center, float radius, int rings, int segments) {
  TriMesh m;
  const double pi = 3.14159265358979323846;
  m.vertices.push_back(center + Vec3f(0, 0, radius));
  for (int r = 1; r < rings; ++r) {
    const double theta = pi * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * pi * s / segments;
      m.vertices.push_back(center + radius * Vec3f(std::sin(theta) * std::cos(phi),
                                                   std::sin(theta) * std::sin(phi),
                                                   std::cos(theta)));
    }
  }
  m.vertices.push_back(center + Vec3f(0, 0, -radius));
  const int south = static_cast<int>(m.vertices.size()) - 1;
  auto ring = [&](int r, int s) { return 1 + (r - 1) * segments + (s % segments); };
  for (int s = 0; s < segments; ++s) m.faces.emplace_back(0, ring(1, s), ring(1, s + 1));
  for (int r = 1; r + 1 < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      m.faces.emplace_back(ring(r, s), ring(r + 1, s), ring(r + 1, s + 1));
      m.faces.emplace_back(ring(r, s), ring(r + 1, s + 1), ring(r, s + 1));
    }
  }
  for (int s = 0; s < segments; ++s) {
    m.faces.emplace_back(south, ring(rings - 1, s + 1), ring(rings - 1, s));
  }
  computeVertexNormals(m);
  return m;
}

TriMesh makeQuad(const Vec3f& center, const Vec3f& normal, float size, int n) {
  TriMesh m;
  const Vec3f nz = normal.normalized();
  const Vec3f helper = std::abs(nz.x()) < 0.9f ? Vec3f::UnitX() : Vec3f::UnitY();
  const Vec3f u = nz.cross(helper).normalized();
  const Vec3f v = nz.cross(u);
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      m.vertices.push_back(center + size * ((float(i) / n - 0.5f) * u + (float(j) / n - 0.5f) * v));
    }
  }
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      m.faces.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.faces.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  }
  computeVertexNormals(m);
  return m;
}

namespace {

/// Spreads the low 10 bits of @p x to every third bit (Morton code helper).
std::uint32_t spreadBits(std::uint32_t x) {
  x &= 0x3ffu;
  x = (x | (x << 16)) & 0x030000ffu;
  x = (x | (x << 8)) & 0x0300f00fu;
  x = (x | (x << 4)) & 0x030c30c3u;
  x = (x | (x << 2)) & 0x09249249u;
  return x;
}

}  // namespace

TriMesh sortVerticesSpatially(const TriMesh& mesh) {
  const int n = static_cast<int>(mesh.vertices.size());
  if (n == 0) return mesh;
  Vec3f lo = mesh.vertices[0], hi = lo;
  for (const Vec3f& v : mesh.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  const Vec3f scale = (hi - lo).cwiseMax(Vec3f::Constant(1e-12f)).cwiseInverse() * 1023.0f;
  std::vector<std::pair<std::uint32_t, int>> keys(n);
  for (int i = 0; i < n; ++i) {
    const Vec3f q = (mesh.vertices[i] - lo).cwiseProduct(scale);
    const auto c = [&](int a) { return static_cast<std::uint32_t>(std::clamp(q[a], 0.0f, 1023.0f)); };
    keys[i] = {spreadBits(c(0)) | (spreadBits(c(1)) << 1) | (spreadBits(c(2)) << 2), i};
  }
  std::stable_sort(keys.begin(), keys.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<int> newIndex(n);
  TriMesh out;
  out.vertices.resize(n);
  if (mesh.hasNormals()) out.normals.resize(n);
  if (mesh.hasColors()) out.colors.resize(n);
  for (int k = 0; k < n; ++k) {
    const int old = keys[k].second;
    newIndex[old] = k;
    out.vertices[k] = mesh.vertices[old];
    if (mesh.hasNormals()) out.normals[k] = mesh.normals[old];
    if (mesh.hasColors()) out.colors[k] = mesh.colors[old];
  }
  out.faces.reserve(mesh.faces.size());
  for (const Vec3i& f : mesh.faces) out.faces.emplace_back(newIndex[f[0]], newIndex[f[1]], newIndex[f[2]]);
  std::stable_sort(out.faces.begin(), out.faces.end(), [](const Vec3i& a, const Vec3i& b) {
    return a.minCoeff() < b.minCoeff();
  });
  return out;
}

void appendMesh(TriMesh& into, const TriMesh& part) {
  const bool empty = into.vertices.empty();
  const bool normals = empty ? part.hasNormals() : into.hasNormals() && part.hasNormals();
  const bool colors = empty ? part.hasColors() : into.hasColors() && part.hasColors();
  const int offset = static_cast<int>(into.vertices.size());
  into.vertices.insert(into.vertices.end(), part.vertices.begin(), part.vertices.end());
  if (normals) {
    into.normals.insert(into.normals.end(), part.normals.begin(), part.normals.end());
  } else {
    into.normals.clear();
  }
  if (colors) {
    into.colors.insert(into.colors.end(), part.colors.begin(), part.colors.end());
  } else {
    into.colors.clear();
  }
  for (const Vec3i& f : part.faces) into.faces.push_back(f + Vec3i::Constant(offset));
}

TriMesh transformMesh(const TriMesh& mesh, const Eigen::Matrix4f& T) {
  TriMesh out = mesh;
  const Eigen::Matrix3f R = T.topLeftCorner<3, 3>();
  const Vec3f t = T.topRightCorner<3, 1>();
  for (Vec3f& v : out.vertices) v = R * v + t;
  for (Vec3f& n : out.normals) n = R * n;
  return out;
}

}  // namespace simulcap
