#include "cloth/ClothShapes.h"

#include <algorithm>
#include <cmath>

namespace simulcap {

TriMesh makeClothGrid(int nu, int nv, float h, const Vec3f& origin, const Vec3f& u,
                      const Vec3f& v) {
  TriMesh m;
  const int row = nu + 1;
  for (int j = 0; j <= nv; ++j) {
    for (int i = 0; i <= nu; ++i) m.vertices.push_back(origin + (i * h) * u + (j * h) * v);
  }
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      const int a = j * row + i, b = a + 1, c = a + row + 1, d = a + row;
      if ((i + j) % 2 == 0) {  // diagonal a-c
        m.faces.emplace_back(a, b, c);
        m.faces.emplace_back(a, c, d);
      } else {  // diagonal b-d
        m.faces.emplace_back(a, b, d);
        m.faces.emplace_back(b, c, d);
      }
    }
  }
  computeVertexNormals(m);
  return m;
}

TriMesh makeClothLattice(int nu, int nv, float h, const Vec3f& origin, const Vec3f& u,
                         const Vec3f& v) {
  TriMesh m;
  const int row = nu + 1;
  const float dy = 0.5f * std::sqrt(3.0f) * h;
  for (int j = 0; j <= nv; ++j) {
    const float shift = (j % 2) ? 0.5f * h : 0.0f;
    for (int i = 0; i <= nu; ++i) m.vertices.push_back(origin + (i * h + shift) * u + (j * dy) * v);
  }
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      const int a = j * row + i, b = a + 1, c = a + row + 1, d = a + row;
      if (j % 2 == 0) {  // row j+1 is shifted right: triangles (a, b, d) and (b, c, d)
        m.faces.emplace_back(a, b, d);
        m.faces.emplace_back(b, c, d);
      } else {  // row j is shifted right: (a, b, c) and (a, c, d)
        m.faces.emplace_back(a, b, c);
        m.faces.emplace_back(a, c, d);
      }
    }
  }
  computeVertexNormals(m);
  return m;
}

TriMesh makeClothTube(float radius, float height, float edge, float z0) {
  TriMesh m;
  const double pi = 3.14159265358979323846;
  const int seg = std::max(3, static_cast<int>(std::lround(2 * pi * radius / edge)));
  const double dz = 0.5 * std::sqrt(3.0) * (2 * pi * radius / seg);
  const int rings = std::max(1, static_cast<int>(std::lround(height / dz)));
  for (int r = 0; r <= rings; ++r) {
    const double z = z0 + height * r / rings;
    const double shift = (r % 2) ? 0.5 : 0.0;
    for (int s = 0; s < seg; ++s) {
      const double phi = 2 * pi * (s + shift) / seg;
      m.vertices.emplace_back(static_cast<float>(radius * std::cos(phi)),
                              static_cast<float>(radius * std::sin(phi)), static_cast<float>(z));
    }
  }
  auto id = [seg](int r, int s) { return r * seg + ((s % seg) + seg) % seg; };
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < seg; ++s) {
      // Outward normals: (phi direction) x (z direction) points outwards.
      if (r % 2 == 0) {  // ring r+1 is shifted by +half a segment
        m.faces.emplace_back(id(r, s), id(r, s + 1), id(r + 1, s));
        m.faces.emplace_back(id(r, s + 1), id(r + 1, s + 1), id(r + 1, s));
      } else {  // ring r is shifted
        m.faces.emplace_back(id(r, s), id(r, s + 1), id(r + 1, s + 1));
        m.faces.emplace_back(id(r, s), id(r + 1, s + 1), id(r + 1, s));
      }
    }
  }
  computeVertexNormals(m);
  return m;
}

}  // namespace simulcap
