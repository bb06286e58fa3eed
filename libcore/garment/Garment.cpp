#include "garment/Garment.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Polygon_mesh_processing/compute_normal.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Side_of_triangle_mesh.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <optional>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "body/Kinematics.h"
#include "body/Skeleton.h"
#include "cloth/ClothModel.h"
#include "mesh/CgalSurface.h"

namespace simulcap {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using cgal_surface::Kernel;
using cgal_surface::Point;
using CgalMesh = cgal_surface::Surface;
using Primitive = CGAL::AABB_face_graph_triangle_primitive<CgalMesh>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

constexpr double kPi = 3.14159265358979323846;

CgalMesh toCgal(const std::vector<Vec3f>& vertices, const std::vector<Vec3i>& faces) {
  return cgal_surface::toSurface(vertices, faces, "garment");
}

TriMesh fromCgal(CgalMesh& m) { return cgal_surface::fromSurface(m); }

JointPositions restJointsOf(const BodyModel& body, const std::vector<Vec3f>& rest) {
  JointPositions j;
  for (int k = 0; k < kJointCount; ++k) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (const auto& [v, w] : body.jointRegressor[k]) s += double(w) * rest[v].cast<double>();
    j[k] = s;
  }
  return j;
}

/// Keeps the faces of the largest connected component (sharing vertices) and compacts.
TriMesh largestComponent(const std::vector<Vec3f>& vertices, const std::vector<Vec3i>& faces) {
  std::vector<int> parent(vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (const Vec3i& f : faces) {
    for (int k = 1; k < 3; ++k) {
      const int a = find(f[0]), b = find(f[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::map<int, int> count;
  for (const Vec3i& f : faces) ++count[find(f[0])];
  int best = -1, bestCount = 0;
  for (const auto& [root, c] : count) {
    if (c > bestCount) best = root, bestCount = c;
  }
  TriMesh out;
  std::vector<int> remap(vertices.size(), -1);
  for (const Vec3i& f : faces) {
    if (find(f[0]) != best) continue;
    Vec3i t;
    for (int k = 0; k < 3; ++k) {
      int& r = remap[f[k]];
      if (r < 0) {
        r = int(out.vertices.size());
        out.vertices.push_back(vertices[f[k]]);
      }
      t[k] = r;
    }
    out.faces.push_back(t);
  }
  return out;
}

/// The part {f >= 0} of the mesh (level values per vertex, linear on faces), cut exactly
/// along f = 0; new vertices interpolate @p positions.
TriMesh clipByLevel(const std::vector<Vec3f>& positions, const std::vector<Vec3i>& faces,
                    std::vector<double> f, double snap) {
  for (double& v : f) {
    if (std::abs(v) < snap) v = v >= 0 ? snap : -snap;  // no slivers at the cut
  }
  std::vector<Vec3f> verts;
  std::vector<int> keepIndex(positions.size(), -1);
  std::unordered_map<long long, int> cutIndex;
  auto keep = [&](int i) {
    if (keepIndex[i] < 0) {
      keepIndex[i] = int(verts.size());
      verts.push_back(positions[i]);
    }
    return keepIndex[i];
  };
  auto cut = [&](int a, int b) {
    const long long key = (long long)std::min(a, b) * (long long)positions.size() + std::max(a, b);
    auto it = cutIndex.find(key);
    if (it != cutIndex.end()) return it->second;
    const double t = f[a] / (f[a] - f[b]);
    verts.push_back(positions[a] + float(t) * (positions[b] - positions[a]));
    cutIndex.emplace(key, int(verts.size()) - 1);
    return int(verts.size()) - 1;
  };
  std::vector<Vec3i> out;
  for (const Vec3i& t : faces) {
    int poly[4], n = 0;
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (f[a] > 0) poly[n++] = keep(a);
      if ((f[a] > 0) != (f[b] > 0)) poly[n++] = cut(a, b);
    }
    for (int k = 1; k + 1 < n; ++k) out.emplace_back(poly[0], poly[k], poly[k + 1]);
  }
  return largestComponent(verts, out);
}

/// Signed distance of a point to a plane through @p c with unit normal @p n.
double planeLevel(const Vec3f& p, const Eigen::Vector3d& c, const Eigen::Vector3d& n) {
  return (p.cast<double>() - c).dot(n);
}

/// The shirts, trousers and shorts: the body offset along its normals, cut by planes.
TriMesh offsetAndCut(const BodyModel& body, const std::vector<Vec3f>& rest,
                     const JointPositions& J, GarmentType type, double ease) {
  TriMesh bodyMesh;
  bodyMesh.vertices = rest;
  bodyMesh.faces = body.faces;
  computeVertexNormals(bodyMesh);

  // Offset: the ease, but never more than 40% of the free distance along the normal, so
  // that concave places (armpits, the gap between the thighs) stay outside the body.
  CgalMesh cm = toCgal(rest, body.faces);
  AabbTree tree(faces(cm).first, faces(cm).second, cm);
  tree.accelerate_distance_queries();
  std::vector<Vec3f> displaced(rest.size());
  for (std::size_t i = 0; i < rest.size(); ++i) {
    const Vec3f n = bodyMesh.normals[i];
    double e = ease;
    const Vec3f o = rest[i] + 1e-4f * n;
    Kernel::Ray_3 ray(Point(o.x(), o.y(), o.z()), Kernel::Vector_3(n.x(), n.y(), n.z()));
    if (auto hit = tree.first_intersection(ray)) {
      if (const Point* p = boost::get<Point>(&hit->first)) {
        const double t = std::sqrt(CGAL::squared_distance(*p, ray.source()));
        e = std::min(e, 0.4 * t);
      }
    }
    displaced[i] = rest[i] + float(e) * n;
  }

  // Cut levels on the rest body (smooth planes, not the jagged part-label borders).
  using V3 = Eigen::Vector3d;
  const V3 up(0, 1, 0);
  std::vector<std::function<double(const Vec3f&)>> keep;
  const double waistY = J[kPelvis].y() + 0.6 * (J[kSpine1].y() - J[kPelvis].y());
  auto limbCut = [&](int from, int to, double fraction, double extra) {
    // keep the side of the plane perpendicular to bone from->to, at the given fraction
    const V3 d = (J[to] - J[from]).normalized();
    const V3 c = J[from] + fraction * (J[to] - J[from]) + extra * d;
    keep.push_back([c, d](const Vec3f& p) { return -planeLevel(p, c, d); });
  };
  const bool shirt = type == GarmentType::kTShirt || type == GarmentType::kLongSleeve;
  if (shirt) {
    // the neck: a bowl y = y_neck + 1.5 x^2 (1/m), level with the neck joint around the
    // neck and rising over the shoulders, whose tops reach the neck joint's height
    const double neckY = J[kNeck].y(), neckX = J[kNeck].x();
    keep.push_back([neckY, neckX](const Vec3f& p) {
      const double dx = p.x() - neckX;
      return neckY + 1.5 * dx * dx - p.y();
    });
    const V3 hemC(0, J[kPelvis].y() - 0.02, 0);
    keep.push_back([hemC, up](const Vec3f& p) { return planeLevel(p, hemC, up); });
    if (type == GarmentType::kTShirt) {
      limbCut(kLeftShoulder, kLeftElbow, 0.5, 0.0);
      limbCut(kRightShoulder, kRightElbow, 0.5, 0.0);
    } else {
      limbCut(kLeftElbow, kLeftWrist, 1.0, -0.015);
      limbCut(kRightElbow, kRightWrist, 1.0, -0.015);
    }
  } else {
    const V3 waistC(0, waistY, 0);
    keep.push_back([waistC, up](const Vec3f& p) { return -planeLevel(p, waistC, up); });
    if (type == GarmentType::kTrousers) {
      limbCut(kLeftKnee, kLeftAnkle, 1.0, -0.04);
      limbCut(kRightKnee, kRightAnkle, 1.0, -0.04);
    } else {
      limbCut(kLeftHip, kLeftKnee, 0.45, 0.0);
      limbCut(kRightHip, kRightKnee, 0.45, 0.0);
    }
  }
  std::vector<double> level(rest.size());
  for (std::size_t i = 0; i < rest.size(); ++i) {
    double v = 1e9;
    for (const auto& k : keep) v = std::min(v, k(rest[i]));
    level[i] = v;
  }
  // Cut the displaced surface with the levels measured on the body: f is linear on each
  // face of either, so the loops follow the planes to within the face size.
  return clipByLevel(displaced, body.faces, level, 0.002);
}

/// The skirt: a tube around the hips from the waist to the knees; at each height its
/// radius (per angle about the pelvis axis) is the widest body section at or above it,
/// plus an ease that flares towards the hem, so it hangs free of the legs.
TriMesh skirtTube(const std::vector<Vec3f>& rest, const JointPositions& J, double ease,
                  double flare, double edge) {
  const double waistY = J[kPelvis].y() + 0.6 * (J[kSpine1].y() - J[kPelvis].y());
  const double hemY = 0.5 * (J[kLeftKnee].y() + J[kRightKnee].y());
  const double cx = J[kPelvis].x(), cz = J[kPelvis].z();
  const int bins = 90;
  const double rowStep = 0.005;
  const int rows = int(std::ceil((waistY - hemY) / rowStep)) + 1;
  // body extent per (row, angle bin), over a band of +-1 cm
  std::vector<std::vector<double>> extent(rows, std::vector<double>(bins, 0.0));
  for (const Vec3f& p : rest) {
    const double y = p.y();
    if (y < hemY - 0.02 || y > waistY + 0.02) continue;
    const double dx = p.x() - cx, dz = p.z() - cz;
    const double r = std::hypot(dx, dz);
    if (r > 0.45) continue;  // arms and hands (not at this height in the T-pose anyway)
    double a = std::atan2(dz, dx);
    const int b = (int(std::floor((a + kPi) / (2 * kPi) * bins)) % bins + bins) % bins;
    for (int row = 0; row < rows; ++row) {
      const double ry = waistY - row * rowStep;
      if (std::abs(ry - y) <= 0.01) extent[row][b] = std::max(extent[row][b], r);
    }
  }
  // hang free: widest section at or above; dilate over angle, then smooth
  for (int row = 1; row < rows; ++row) {
    for (int b = 0; b < bins; ++b) extent[row][b] = std::max(extent[row][b], extent[row - 1][b]);
  }
  for (auto& ring : extent) {
    std::vector<double> d(bins, 0.0);
    for (int b = 0; b < bins; ++b) {
      for (int k = -3; k <= 3; ++k) d[b] = std::max(d[b], ring[((b + k) % bins + bins) % bins]);
    }
    for (int pass = 0; pass < 4; ++pass) {
      std::vector<double> s(bins);
      for (int b = 0; b < bins; ++b) {
        s[b] = 0.25 * d[(b + bins - 1) % bins] + 0.5 * d[b] + 0.25 * d[(b + 1) % bins];
      }
      d = s;
    }
    ring = d;
  }
  auto radius = [&](double y, double angle) {
    const double rr = std::clamp((waistY - y) / rowStep, 0.0, double(rows - 1));
    const int r0 = std::min(int(rr), rows - 2);
    const double fr = rr - r0;
    const double bb = (angle + kPi) / (2 * kPi) * bins - 0.5;
    const int b0 = int(std::floor(bb));
    const double fb = bb - b0;
    auto at = [&](int row, int b) { return extent[row][((b % bins) + bins) % bins]; };
    const double v0 = (1 - fb) * at(r0, b0) + fb * at(r0, b0 + 1);
    const double v1 = (1 - fb) * at(r0 + 1, b0) + fb * at(r0 + 1, b0 + 1);
    const double t = (waistY - y) / (waistY - hemY);
    return (1 - fr) * v0 + fr * v1 + ease + flare * t * t;
  };
  // a staggered tube grid at about the requested edge (remeshed afterwards)
  double meanR = 0.0;
  for (int b = 0; b < bins; ++b) meanR += radius(0.5 * (waistY + hemY), 2 * kPi * b / bins - kPi);
  meanR /= bins;
  const int cols = std::max(12, int(std::lround(2 * kPi * meanR / edge)));
  const int gridRows = std::max(2, int(std::lround((waistY - hemY) / (edge * 0.866)))) + 1;
  TriMesh tube;
  for (int i = 0; i < gridRows; ++i) {
    const double y = waistY - (waistY - hemY) * i / (gridRows - 1);
    for (int k = 0; k < cols; ++k) {
      const double a = 2 * kPi * (k + 0.5 * (i % 2)) / cols - kPi;
      const double r = radius(y, a);
      tube.vertices.emplace_back(float(cx + r * std::cos(a)), float(y), float(cz + r * std::sin(a)));
    }
  }
  // angle increases from +x towards +z; seen from outside, going down (-y) then along the
  // angle is counter-clockwise when ordered (top k, top k+1, bottom k) reversed accordingly
  for (int i = 0; i + 1 < gridRows; ++i) {
    for (int k = 0; k < cols; ++k) {
      const int a = i * cols + k, b = i * cols + (k + 1) % cols;
      const int c = (i + 1) * cols + k, d = (i + 1) * cols + (k + 1) % cols;
      if (i % 2 == 0) {
        tube.faces.emplace_back(a, b, c);
        tube.faces.emplace_back(b, d, c);
      } else {
        tube.faces.emplace_back(a, d, c);
        tube.faces.emplace_back(a, b, d);
      }
    }
  }
  // orient outward: the normal of the first face must point away from the axis
  const Vec3f& p0 = tube.vertices[tube.faces[0][0]];
  const Vec3f n0 = (tube.vertices[tube.faces[0][1]] - p0).cross(tube.vertices[tube.faces[0][2]] - p0);
  if (n0.x() * (p0.x() - cx) + n0.z() * (p0.z() - cz) < 0) {
    for (Vec3i& f : tube.faces) std::swap(f[1], f[2]);
  }
  return tube;
}

TriMesh remesh(const TriMesh& in, double edge, int iterations) {
  CgalMesh m = toCgal(in.vertices, in.faces);
  // split the boundary first so that the loops keep their shape at the target edge
  std::vector<CgalMesh::Edge_index> border;
  for (auto e : m.edges()) {
    if (m.is_border(e)) border.push_back(e);
  }
  PMP::split_long_edges(border, edge, m);
  PMP::isotropic_remeshing(faces(m), edge, m,
                           CGAL::parameters::number_of_iterations(iterations)
                               .protect_constraints(false)
                               .relax_constraints(true));
  return fromCgal(m);
}

/// Moves every vertex closer to the closed body than @p clearance (or inside it) out to
/// @p clearance from its closest body point: the remeshing projects onto the offset
/// surface, whose triangles may cut into the body in concave places at coarse edges.
void pushOutside(TriMesh& g, const std::vector<Vec3f>& rest, const std::vector<Vec3i>& faces,
                 double clearance) {
  CgalMesh m = toCgal(rest, faces);
  AabbTree tree(CGAL::faces(m).first, CGAL::faces(m).second, m);
  tree.accelerate_distance_queries();
  CGAL::Side_of_triangle_mesh<CgalMesh, Kernel> side(tree);
  for (Vec3f& v : g.vertices) {
    const Point p(v.x(), v.y(), v.z());
    const auto [c, face] = tree.closest_point_and_primitive(p);
    const bool inside = side(p) == CGAL::ON_BOUNDED_SIDE;
    const double d = std::sqrt(CGAL::squared_distance(p, c));
    if (!inside && d >= clearance) continue;
    Kernel::Vector_3 dir = inside ? c - p : p - c;
    if (d < 1e-9) dir = PMP::compute_face_normal(face, m);
    dir = dir / std::sqrt(dir.squared_length());
    const Point q = c + clearance * dir;
    v = Vec3f(float(q.x()), float(q.y()), float(q.z()));
  }
}

}  // namespace

const char* garmentTypeName(GarmentType type) {
  switch (type) {
    case GarmentType::kTShirt: return "tshirt";
    case GarmentType::kLongSleeve: return "long_sleeve";
    case GarmentType::kTrousers: return "trousers";
    case GarmentType::kShorts: return "shorts";
    case GarmentType::kSkirt: return "skirt";
  }
  return "unknown";
}

const std::vector<GarmentType>& allGarmentTypes() {
  static const std::vector<GarmentType> all = {GarmentType::kTShirt, GarmentType::kLongSleeve,
                                               GarmentType::kTrousers, GarmentType::kShorts,
                                               GarmentType::kSkirt};
  return all;
}

double garmentDefaultEase(GarmentType type) {
  // the upper garments 5 mm wider than the lower ones, so where a shirt's hem overlaps
  // the waist band of trousers or shorts at rest (offset along the same normals) it lies
  // outside them
  switch (type) {
    case GarmentType::kTShirt:
    case GarmentType::kLongSleeve: return 0.025;
    case GarmentType::kSkirt: return 0.03;
    default: return 0.02;
  }
}

int garmentBoundaryLoopCount(GarmentType type) {
  switch (type) {
    case GarmentType::kTShirt:
    case GarmentType::kLongSleeve: return 4;
    case GarmentType::kSkirt: return 2;
    default: return 3;
  }
}

std::vector<Vec3f> restBodyVertices(const BodyModel& body, const Eigen::VectorXd& beta) {
  if (beta.size() != 0 && beta.size() != body.shapeCount()) {
    throw std::invalid_argument("restBodyVertices: beta has " + std::to_string(beta.size()) +
                                " coefficients, the body " + std::to_string(body.shapeCount()));
  }
  std::vector<Vec3f> rest = body.templateVertices;
  if (beta.size() == 0) return rest;
  const Eigen::VectorXf d = body.shapeDirs * beta.cast<float>();
  for (int i = 0; i < body.vertexCount(); ++i) rest[i] += d.segment<3>(3 * i);
  return rest;
}

TriMesh makeGarment(const BodyModel& body, const Eigen::VectorXd& beta, GarmentType type,
                    const GarmentOptions& options) {
  if (!(options.edgeLength > 0)) {
    throw std::invalid_argument("makeGarment: edge length must be positive");
  }
  const std::vector<Vec3f> rest = restBodyVertices(body, beta);
  const JointPositions J = restJointsOf(body, rest);
  const double ease = options.ease > 0 ? options.ease : garmentDefaultEase(type);
  const bool skirt = type == GarmentType::kSkirt;
  TriMesh region = skirt ? skirtTube(rest, J, ease, options.skirtFlare, options.edgeLength)
                         : offsetAndCut(body, rest, J, type, ease);
  // CGAL's isotropic remeshing keeps edges within [4/5, 4/3] of its target and ends with
  // a mean about 10% below it on the cut body: aim 10% above the requested length there
  // (the skirt's tube grid starts at the requested length and stays near it).
  TriMesh out = remesh(region, (skirt ? 1.0 : 1.1) * options.edgeLength,
                       options.remeshIterations);
  pushOutside(out, rest, body.faces, std::min(0.005, 0.5 * ease));
  out = sortVerticesSpatially(out);  // memory order follows space (simulation speed)
  computeVertexNormals(out);
  const std::string problem = validateClothMesh(out);
  if (!problem.empty()) {
    throw std::runtime_error(std::string("makeGarment(") + garmentTypeName(type) + "): " + problem);
  }
  return out;
}

}  // namespace simulcap
