#include "body/DefaultBodyMesh.h"

#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <openvdb/openvdb.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "body/DefaultBody.h"
#include "mesh/CgalSurface.h"
#include "mesh/MeshChecks.h"

namespace simulcap {

namespace {

using cgal_surface::Kernel;
using CgalMesh = cgal_surface::Surface;

CgalMesh toCgal(const std::vector<Eigen::Vector3d>& vertices, const std::vector<Vec3i>& faces) {
  return cgal_surface::toSurface(vertices, faces, "default body");
}

}  // namespace

namespace default_body {

Eigen::Vector3d projectToSurface(const Anatomy& anatomy, Eigen::Vector3d p) {
  for (int it = 0; it < 4; ++it) {
    const double d = bodyDistance(anatomy, p);
    if (std::abs(d) < 1e-7) break;
    const Eigen::Vector3d g = bodyGradient(anatomy, p);
    const double g2 = g.squaredNorm();
    if (g2 < 1e-12) break;
    Eigen::Vector3d step = d * g / g2;
    const double n = step.norm();
    if (n > 0.01) step *= 0.01 / n;  // never jump across a gap
    p -= step;
  }
  return p;
}

namespace {

/// @brief The level set of the anatomy as an OpenVDB grid: only 8^3 blocks near the
/// surface are evaluated (exactly, per voxel); the inside is filled by the sign flood fill.
openvdb::FloatGrid::Ptr levelSet(const Anatomy& anatomy, double voxel) {
  const double band = 3.0 * voxel;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = -lo;
  for (const Limb& l : anatomy.limbs) lo = lo.cwiseMin(l.boxMin), hi = hi.cwiseMax(l.boxMax);
  lo.array() -= 4 * band;
  hi.array() += 4 * band;
  constexpr int kB = 8;
  Eigen::Vector3i b0, nb;
  for (int i = 0; i < 3; ++i) {
    b0[i] = static_cast<int>(std::floor(lo[i] / voxel / kB));
    nb[i] = static_cast<int>(std::ceil(hi[i] / voxel / kB)) - b0[i];
  }
  const int blocks = nb.prod();
  const double blockRadius = 0.5 * std::sqrt(3.0) * kB * voxel;
  std::vector<std::vector<float>> values(blocks);
  tbb::parallel_for(0, blocks, [&](int bi) {
    const Eigen::Vector3i b(bi % nb.x(), (bi / nb.x()) % nb.y(), bi / (nb.x() * nb.y()));
    const Eigen::Vector3i base = (b + b0) * kB;
    const Eigen::Vector3d centre = (base.cast<double>().array() + 0.5 * (kB - 1)) * voxel;
    const double dc = bodyDistance(anatomy, centre);
    if (std::abs(dc) > 1.5 * blockRadius + band) return;
    std::vector<float>& out = values[bi];
    out.resize(kB * kB * kB);
    for (int x = 0; x < kB; ++x)
      for (int y = 0; y < kB; ++y)
        for (int z = 0; z < kB; ++z) {
          const Eigen::Vector3d p = (base + Eigen::Vector3i(x, y, z)).cast<double>() * voxel;
          const double d = std::clamp(bodyDistance(anatomy, p), -band, band);
          out[(x * kB + y) * kB + z] = static_cast<float>(d);
        }
  });
  auto grid = openvdb::FloatGrid::create(static_cast<float>(band));
  grid->setTransform(openvdb::math::Transform::createLinearTransform(voxel));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  auto acc = grid->getAccessor();
  for (int bi = 0; bi < blocks; ++bi) {
    if (values[bi].empty()) continue;
    const Eigen::Vector3i b(bi % nb.x(), (bi / nb.x()) % nb.y(), bi / (nb.x() * nb.y()));
    const Eigen::Vector3i base = (b + b0) * kB;
    for (int x = 0; x < kB; ++x)
      for (int y = 0; y < kB; ++y)
        for (int z = 0; z < kB; ++z) {
          acc.setValueOn(openvdb::Coord(base.x() + x, base.y() + y, base.z() + z),
                         values[bi][(x * kB + y) * kB + z]);
        }
  }
  openvdb::tools::signedFloodFill(grid->tree());
  return grid;
}

/// @brief The zero crossing of the implicit function on the line p + s n nearest to p
/// (|s| < 2 cm, marching then bisection), or false if there is none.
bool projectAlong(const Anatomy& anatomy, const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                  Eigen::Vector3d& out) {
  const double d0 = bodyDistance(anatomy, p);
  if (std::abs(d0) < 1e-7) {
    out = p;
    return true;
  }
  constexpr double kStep = 0.0005, kReach = 0.02;
  for (const double dir : {d0 > 0 ? -1.0 : 1.0, d0 > 0 ? 1.0 : -1.0}) {
    double a = 0.0, da = d0;
    for (double s = kStep; s <= kReach + 1e-12; s += kStep) {
      const double db = bodyDistance(anatomy, p + dir * s * n);
      if ((db > 0) != (da > 0)) {
        double lo = a, hi = s;
        for (int it = 0; it < 12; ++it) {
          const double mid = 0.5 * (lo + hi);
          const double dm = bodyDistance(anatomy, p + dir * mid * n);
          ((dm > 0) == (da > 0) ? lo : hi) = mid;
        }
        out = p + dir * 0.5 * (lo + hi) * n;
        return true;
      }
      a = s, da = db;
    }
  }
  return false;
}

/// @brief Projects moved and new vertices of CGAL's remesher onto the implicit surface
/// along the mesh normal at the vertex (robust where a new vertex sits in the middle of a
/// thin part, e.g. a chord across the thumb, where the implicit gradient is unreliable),
/// falling back to Newton steps.
struct ImplicitProjection {
  const Anatomy* anatomy;
  const CgalMesh* mesh;
  Kernel::Point_3 operator()(CgalMesh::Vertex_index v) const {
    const Kernel::Point_3& p = mesh->point(v);
    const Eigen::Vector3d q(p.x(), p.y(), p.z());
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (auto h : CGAL::halfedges_around_target(mesh->halfedge(v), *mesh)) {
      if (mesh->is_border(h)) continue;
      const auto& a = mesh->point(mesh->source(h));
      const auto& b = mesh->point(mesh->target(mesh->next(h)));
      n += (Eigen::Vector3d(b.x(), b.y(), b.z()) - q)
               .cross(Eigen::Vector3d(a.x(), a.y(), a.z()) - q);
    }
    Eigen::Vector3d r;
    if (n.norm() < 1e-14 || !projectAlong(*anatomy, q, n.normalized(), r)) {
      r = projectToSurface(*anatomy, q);
    }
    return {r.x(), r.y(), r.z()};
  }
};

double signedVolume(const std::vector<Eigen::Vector3d>& v, const std::vector<Vec3i>& f) {
  double vol = 0.0;
  for (const Vec3i& t : f) vol += v[t[0]].dot(v[t[1]].cross(v[t[2]]));
  return vol / 6.0;
}

}  // namespace

BodySurface meshAnatomy(const Anatomy& anatomy, double voxelSize, double targetEdge, int iterations,
                        const std::vector<RefineRegion>& refine) {
  openvdb::initialize();
  const openvdb::FloatGrid::Ptr grid = levelSet(anatomy, voxelSize);
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  // Adaptivity 0.5 merges flat regions into fewer, larger polygons: the remesher would
  // otherwise spend most of its time collapsing them.
  openvdb::tools::volumeToMesh(*grid, points, triangles, quads, 0.0, 0.5, true);

  BodySurface s;
  s.vertices.reserve(points.size());
  for (const auto& p : points) s.vertices.emplace_back(p.x(), p.y(), p.z());
  for (const auto& t : triangles) s.faces.emplace_back(t[0], t[1], t[2]);
  for (const auto& q : quads) {
    const double d02 = (s.vertices[q[0]] - s.vertices[q[2]]).squaredNorm();
    const double d13 = (s.vertices[q[1]] - s.vertices[q[3]]).squaredNorm();
    if (d02 <= d13) {
      s.faces.emplace_back(q[0], q[1], q[2]);
      s.faces.emplace_back(q[0], q[2], q[3]);
    } else {
      s.faces.emplace_back(q[0], q[1], q[3]);
      s.faces.emplace_back(q[1], q[2], q[3]);
    }
  }
  if (signedVolume(s.vertices, s.faces) < 0.0) {
    for (Vec3i& f : s.faces) std::swap(f[1], f[2]);
  }
  if (targetEdge <= 0.0) return s;

  CgalMesh mesh = toCgal(s.vertices, s.faces);
  namespace PMP = CGAL::Polygon_mesh_processing;
  auto inRegion = [&](CgalMesh::Face_index f, const RefineRegion* only) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      const auto& p = mesh.point(v);
      c += Eigen::Vector3d(p.x(), p.y(), p.z()) / 3.0;
    }
    for (const RefineRegion& r : refine) {
      if (only && &r != only) continue;
      if ((c.array() >= r.boxMin.array()).all() && (c.array() <= r.boxMax.array()).all()) {
        return true;
      }
    }
    return false;
  };
  // The refined regions are left out of the uniform pass (whose long edges could fold
  // across a part thinner than them, e.g. the fingers) and remeshed from the fine
  // volumeToMesh triangles.
  std::vector<CgalMesh::Face_index> selected;
  for (auto f : mesh.faces()) {
    if (!inRegion(f, nullptr)) selected.push_back(f);
  }
  PMP::isotropic_remeshing(selected, targetEdge, mesh,
                           CGAL::parameters::number_of_iterations(iterations)
                               .projection_functor(ImplicitProjection{&anatomy, &mesh}));
  for (const RefineRegion& r : refine) {
    selected.clear();
    for (auto f : mesh.faces()) {
      if (inRegion(f, &r)) selected.push_back(f);
    }
    PMP::isotropic_remeshing(selected, r.edge, mesh,
                             CGAL::parameters::number_of_iterations(iterations)
                                 .projection_functor(ImplicitProjection{&anatomy, &mesh}));
  }
  mesh.collect_garbage();
  BodySurface out;
  out.vertices.reserve(mesh.number_of_vertices());
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (auto f : mesh.faces()) {
    Vec3i tri;
    int k = 0;
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh))
      tri[k++] = static_cast<int>(v);
    out.faces.push_back(tri);
  }
  return out;
}

}  // namespace default_body
}  // namespace simulcap
