#include "cloth/ClothModel.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "base/Error.h"
#include "cloth/ClothForces.h"
#include "cloth/UniformGrid.h"

namespace simulcap {

namespace {

/// One directed edge a -> b of face f, keyed by the unordered pair (min, max).
struct HalfEdge {
  int lo, hi;  // min(a, b), max(a, b)
  int a, b;    // as the face traverses it
  int face;
  int third;  // the face's vertex opposite the edge
  bool operator<(const HalfEdge& o) const {
    return std::tie(lo, hi, face) < std::tie(o.lo, o.hi, o.face);
  }
};

std::vector<HalfEdge> halfEdges(const TriMesh& mesh) {
  std::vector<HalfEdge> h;
  h.reserve(mesh.faces.size() * 3);
  for (int f = 0; f < static_cast<int>(mesh.faces.size()); ++f) {
    const Vec3i& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
      h.push_back({std::min(a, b), std::max(a, b), a, b, f, c});
    }
  }
  std::sort(h.begin(), h.end());
  return h;
}

std::string pointText(const Vec3f& p) {
  std::ostringstream os;
  os << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return os.str();
}

}  // namespace

std::string validateClothMesh(const TriMesh& mesh) {
  if (std::string p = validateMesh(mesh); !p.empty()) return p;
  if (mesh.faces.empty()) return "the mesh has no faces";
  const int n = static_cast<int>(mesh.vertices.size());
  std::vector<char> used(n, 0);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const Vec3i& t = mesh.faces[f];
    const std::string name = "face " + std::to_string(f) + " (vertices " + std::to_string(t[0]) +
                             ", " + std::to_string(t[1]) + ", " + std::to_string(t[2]) + ")";
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return name + " repeats a vertex";
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
    const double twiceArea = (b - a).cross(c - a).norm();
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    // smallest height = 2 A / longest edge
    if (!(twiceArea > 1e-6 * longest * longest)) {
      std::ostringstream os;
      os << name << " has zero area (" << 0.5 * twiceArea << " m^2, longest edge " << longest
         << " m)";
      return os.str();
    }
    for (int k = 0; k < 3; ++k) used[t[k]] = 1;
  }
  for (int i = 0; i < n; ++i) {
    if (!used[i])
      return "vertex " + std::to_string(i) + " belongs to no face (it would have no mass)";
  }
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  auto lexLess = [&](int i, int j) {
    const Vec3f& p = mesh.vertices[i];
    const Vec3f& q = mesh.vertices[j];
    return std::tie(p.x(), p.y(), p.z(), i) < std::tie(q.x(), q.y(), q.z(), j);
  };
  std::sort(order.begin(), order.end(), lexLess);
  for (int k = 1; k < n; ++k) {
    if (mesh.vertices[order[k - 1]] == mesh.vertices[order[k]]) {
      return "vertices " + std::to_string(order[k - 1]) + " and " + std::to_string(order[k]) +
             " are duplicates (both at " + pointText(mesh.vertices[order[k]]) + ")";
    }
  }
  const std::vector<HalfEdge> h = halfEdges(mesh);
  for (std::size_t i = 0; i < h.size();) {
    std::size_t j = i + 1;
    while (j < h.size() && h[j].lo == h[i].lo && h[j].hi == h[i].hi) ++j;
    const std::string edge =
        "edge (" + std::to_string(h[i].lo) + ", " + std::to_string(h[i].hi) + ")";
    if (j - i > 2) {
      std::string faces;
      for (std::size_t k = i; k < j; ++k) faces += (k > i ? ", " : "") + std::to_string(h[k].face);
      return edge + " is non-manifold: shared by " + std::to_string(j - i) + " faces (" + faces +
             ")";
    }
    if (j - i == 2 && h[i].a == h[i + 1].a) {
      return "faces " + std::to_string(h[i].face) + " and " + std::to_string(h[i + 1].face) +
             " traverse " + edge + " in the same direction (inconsistent orientation)";
    }
    i = j;
  }
  return {};
}

std::vector<float> vertexMassesFromArea(const TriMesh& mesh, double arealDensity) {
  std::vector<double> m(mesh.vertices.size(), 0.0);
  for (const Vec3i& t : mesh.faces) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>();
    const double third = arealDensity * 0.5 * (b - a).cross(c - a).norm() / 3.0;
    for (int k = 0; k < 3; ++k) m[t[k]] += third;
  }
  return std::vector<float>(m.begin(), m.end());
}

ClothModel ClothModel::fromMesh(const TriMesh& mesh, double arealDensity,
                                const std::string& source) {
  if (!(arealDensity > 0.0) || !std::isfinite(arealDensity)) {
    throw InputError(source, "areal density must be > 0");
  }
  if (std::string problem = validateClothMesh(mesh); !problem.empty()) {
    throw InputError(source, "cannot simulate this cloth mesh: " + problem);
  }
  ClothModel m;
  m.restPositions_ = mesh.vertices;
  m.masses_ = vertexMassesFromArea(mesh, arealDensity);
  m.faces_ = mesh.faces;
  const std::vector<HalfEdge> h = halfEdges(mesh);
  for (std::size_t i = 0; i < h.size();) {
    const bool interior = i + 1 < h.size() && h[i + 1].lo == h[i].lo && h[i + 1].hi == h[i].hi;
    m.stretch_.v0.push_back(h[i].lo);
    m.stretch_.v1.push_back(h[i].hi);
    if (interior) {
      // h[i] and h[i+1] traverse the edge in opposite directions (validated): the one
      // that goes lo -> hi is face 1 (edge x0 = lo -> x1 = hi, wing x2).
      const HalfEdge& f1 = h[i].a == h[i].lo ? h[i] : h[i + 1];
      const HalfEdge& f2 = h[i].a == h[i].lo ? h[i + 1] : h[i];
      m.torsion_.v0.push_back(f1.a);
      m.torsion_.v1.push_back(f1.b);
      m.torsion_.v2.push_back(f1.third);
      m.torsion_.v3.push_back(f2.third);
    }
    i += interior ? 2 : 1;
  }
  m.finish();
  return m;
}

ClothModel ClothModel::fromElements(std::vector<Vec3f> restPositions, std::vector<float> masses,
                                    const std::vector<std::array<int, 2>>& springs,
                                    const std::vector<std::array<int, 4>>& hinges,
                                    std::vector<Vec3i> faces) {
  const int n = static_cast<int>(restPositions.size());
  if (masses.size() != restPositions.size()) {
    throw std::invalid_argument("ClothModel::fromElements: one mass per vertex expected");
  }
  for (int i = 0; i < n; ++i) {
    if (!(masses[i] > 0.0f) || !std::isfinite(masses[i]) || !restPositions[i].allFinite()) {
      throw std::invalid_argument("ClothModel::fromElements: vertex " + std::to_string(i) +
                                  " has a bad mass or position");
    }
  }
  auto inRange = [n](int v) { return v >= 0 && v < n; };
  ClothModel m;
  m.restPositions_ = std::move(restPositions);
  m.masses_ = std::move(masses);
  m.faces_ = std::move(faces);
  for (const auto& s : springs) {
    if (!inRange(s[0]) || !inRange(s[1]) || s[0] == s[1]) {
      throw std::invalid_argument("ClothModel::fromElements: bad spring");
    }
    m.stretch_.v0.push_back(s[0]);
    m.stretch_.v1.push_back(s[1]);
  }
  for (const auto& q : hinges) {
    for (int v : q) {
      if (!inRange(v)) throw std::invalid_argument("ClothModel::fromElements: bad hinge");
    }
    m.torsion_.v0.push_back(q[0]);
    m.torsion_.v1.push_back(q[1]);
    m.torsion_.v2.push_back(q[2]);
    m.torsion_.v3.push_back(q[3]);
  }
  m.finish();
  return m;
}

void ClothModel::finish() {
  const auto& x = restPositions_;
  const int n = vertexCount();
  const int ns = stretch_.size(), nh = torsion_.size();
  stretch_.restLength.resize(ns);
  for (int e = 0; e < ns; ++e) {
    stretch_.restLength[e] = (x[stretch_.v1[e]] - x[stretch_.v0[e]]).norm();
  }
  torsion_.restAngle.resize(nh);
  for (int h = 0; h < nh; ++h) {
    torsion_.restAngle[h] =
        dihedralAngle(x[torsion_.v0[h]], x[torsion_.v1[h]], x[torsion_.v2[h]], x[torsion_.v3[h]]);
  }
  torsion_.restNormalSq1.resize(nh);
  torsion_.restNormalSq2.resize(nh);
  for (int h = 0; h < nh; ++h) {
    const Vec3f e = x[torsion_.v1[h]] - x[torsion_.v0[h]];
    torsion_.restNormalSq1[h] = e.cross(x[torsion_.v2[h]] - x[torsion_.v0[h]]).squaredNorm();
    torsion_.restNormalSq2[h] = (x[torsion_.v3[h]] - x[torsion_.v0[h]]).cross(e).squaredNorm();
  }
  // The stretching spring on each hinge's edge (the first one, if several).
  std::vector<std::tuple<int, int, int>> keys(ns);  // (lo, hi, spring)
  for (int e = 0; e < ns; ++e) {
    keys[e] = {std::min(stretch_.v0[e], stretch_.v1[e]), std::max(stretch_.v0[e], stretch_.v1[e]),
               e};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<char> fused(ns, 0);
  torsion_.edgeSpring.assign(nh, -1);
  torsion_.edgeRestLength.assign(nh, 0.0f);
  torsion_.edgeStretch.assign(nh, 0.0f);
  for (int h = 0; h < nh; ++h) {
    const int lo = std::min(torsion_.v0[h], torsion_.v1[h]);
    const int hi = std::max(torsion_.v0[h], torsion_.v1[h]);
    auto it = std::lower_bound(keys.begin(), keys.end(), std::make_tuple(lo, hi, -1));
    for (; it != keys.end() && std::get<0>(*it) == lo && std::get<1>(*it) == hi; ++it) {
      const int e = std::get<2>(*it);
      if (fused[e]) continue;
      fused[e] = 1;
      torsion_.edgeSpring[h] = e;
      torsion_.edgeRestLength[h] = stretch_.restLength[e];
      torsion_.edgeStretch[h] = 1.0f;
      break;
    }
  }
  // Compressed rows by counting: per vertex its free springs, then its hinges, each in
  // increasing element order (the elements are visited in order).
  ClothIncidence& inc = incidence_;
  inc.freeSprings.clear();
  for (int e = 0; e < ns; ++e) {
    if (!fused[e]) inc.freeSprings.push_back(e);
  }
  const int nf = static_cast<int>(inc.freeSprings.size());
  // Items 0 .. nf - 1 are the free springs, then the hinges; each emits its vertices'
  // entries (the value stored is the element, the slot returned is its entry).
  const std::vector<int>* hv[4] = {&torsion_.v0, &torsion_.v1, &torsion_.v2, &torsion_.v3};
  inc.freeSpringEntry.assign(2 * static_cast<std::size_t>(nf), 0);
  inc.hingeEntry.assign(4 * static_cast<std::size_t>(nh), 0);
  BucketLists<int> rows;
  rows.build(n, nf + nh, 1, [&](int item, auto&& emit) {
    if (item < nf) {
      const int e = inc.freeSprings[item];
      const int a = emit(stretch_.v0[e], e), b = emit(stretch_.v1[e], e);
      if (a >= 0) inc.freeSpringEntry[2 * item] = a, inc.freeSpringEntry[2 * item + 1] = b;
      return;
    }
    const int h = item - nf;
    for (int k = 0; k < 4; ++k) {
      const int slot = emit((*hv[k])[h], h);
      if (slot >= 0) inc.hingeEntry[k * static_cast<std::size_t>(nh) + h] = slot;
    }
  });
  inc.rowBegin = std::move(rows.start);
}

double ClothModel::totalMass() const {
  double s = 0.0;
  for (float m : masses_) s += m;
  return s;
}

}  // namespace simulcap
