#include "mesh/TriMesh.h"

#include <Eigen/Geometry>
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

}  // namespace simulcap
