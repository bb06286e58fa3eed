#include "volume/Envelope.h"

#include <Eigen/Geometry>

#include <stdexcept>
#include <utility>

#include <openvdb/openvdb.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/Composite.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>

#include "volume/VdbIO.h"

namespace simulcap {

namespace {

void toVdb(const TriMesh& m, std::vector<openvdb::Vec3s>& points, std::vector<openvdb::Vec3I>& triangles) {
  points.clear();
  triangles.clear();
  for (const Vec3f& v : m.vertices) points.emplace_back(v.x(), v.y(), v.z());
  for (const Vec3i& f : m.faces) triangles.emplace_back(f[0], f[1], f[2]);
}

}  // namespace

TriMesh dressedEnvelope(const TriMesh& body, const std::vector<const TriMesh*>& garments, double thicknessM,
                        double voxelM) {
  if (!(voxelM > 0) || !(thicknessM > 0)) throw std::invalid_argument("dressedEnvelope: voxel and thickness > 0");
  initializeOpenVdb();
  const openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(voxelM);
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  const std::vector<openvdb::Vec4I> noQuads;
  const float band = 3.0f;
  toVdb(body, points, triangles);
  openvdb::FloatGrid::Ptr solid = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xform, points, triangles, band);
  const float half = static_cast<float>(0.5 * thicknessM);
  for (const TriMesh* g : garments) {
    if (!g || g->faces.empty()) continue;
    toVdb(*g, points, triangles);
    const float width = band + half / static_cast<float>(voxelM);
    openvdb::FloatGrid::Ptr shell =
        openvdb::tools::meshToUnsignedDistanceField<openvdb::FloatGrid>(*xform, points, triangles, noQuads, width);
    for (auto it = shell->tree().beginValueOn(); it; ++it) it.setValue(it.getValue() - half);
    openvdb::tools::changeBackground(shell->tree(), shell->background() - half);
    shell->setGridClass(openvdb::GRID_LEVEL_SET);
    openvdb::tools::csgUnion(*solid, *shell);
  }
  return levelSetMesh(*solid);
}

TriMesh levelSetMesh(const openvdb::FloatGrid& grid, double adaptivity) {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(grid, points, triangles, quads, 0.0, adaptivity, true);
  TriMesh m;
  for (const auto& p : points) m.vertices.emplace_back(p.x(), p.y(), p.z());
  for (const auto& t : triangles) m.faces.emplace_back(t[0], t[1], t[2]);
  for (const auto& q : quads) {
    m.faces.emplace_back(q[0], q[1], q[2]);
    m.faces.emplace_back(q[0], q[2], q[3]);
  }
  double volume = 0;  // the divergence theorem: positive when the faces wind outwards
  for (const Vec3i& f : m.faces) {
    volume += m.vertices[f[0]].cast<double>().dot(m.vertices[f[1]].cast<double>().cross(m.vertices[f[2]].cast<double>()));
  }
  if (volume < 0) {
    for (Vec3i& f : m.faces) std::swap(f[1], f[2]);
  }
  return m;
}

}  // namespace simulcap
