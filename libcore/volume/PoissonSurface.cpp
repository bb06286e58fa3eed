#include "volume/PoissonSurface.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include <Eigen/Geometry>
#include <openvdb/math/ConjGradient.h>
#include <openvdb/tools/Filter.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/PoissonSolver.h>
#include <openvdb/tools/ChangeBackground.h>

#include "volume/CanonicalTsdf.h"
#include "volume/Envelope.h"

namespace simulcap {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

/// @brief The faces of @p m's largest connected component (by faces), vertices renumbered;
/// @p count gets the number of components.
TriMesh largestComponent(const TriMesh& m, int* count) {
  std::vector<int> parent(m.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (const Vec3i& f : m.faces) {
    const int a = find(f[0]), b = find(f[1]), c = find(f[2]);
    parent[b] = a, parent[find(c)] = a;
  }
  std::vector<int> faces(m.vertices.size(), 0);
  for (const Vec3i& f : m.faces) ++faces[find(f[0])];
  int best = 0, components = 0;
  for (std::size_t v = 0; v < faces.size(); ++v) {
    if (faces[v] > 0) ++components;
    if (faces[v] > faces[best]) best = static_cast<int>(v);
  }
  if (count) *count = components;
  TriMesh out;
  std::vector<int> index(m.vertices.size(), -1);
  for (const Vec3i& f : m.faces) {
    if (find(f[0]) != best) continue;
    Vec3i g;
    for (int k = 0; k < 3; ++k) {
      if (index[f[k]] < 0) index[f[k]] = static_cast<int>(out.vertices.size()), out.vertices.push_back(m.vertices[f[k]]);
      g[k] = index[f[k]];
    }
    out.faces.push_back(g);
  }
  return out;
}

/// @brief Adds to @p domain every voxel of the box around it that its voxels enclose: not
/// reachable from the box's border without crossing the domain (6-connected flood fill).
void fillEnclosed(openvdb::BoolGrid& domain) {
  domain.tree().voxelizeActiveTiles();  // the dilation leaves whole active leaves as tiles
  openvdb::CoordBBox box = domain.evalActiveVoxelBoundingBox();
  box.expand(1);
  const openvdb::Coord lo = box.min(), dim = box.dim();
  const std::size_t nx = dim.x(), ny = dim.y(), nz = dim.z();
  std::vector<std::uint8_t> state(nx * ny * nz, 0);  // 1 domain, 2 outside
  auto id = [&](int x, int y, int z) { return (static_cast<std::size_t>(z) * ny + y) * nx + x; };
  for (auto it = domain.cbeginValueOn(); it; ++it) {
    const openvdb::Coord c = it.getCoord() - lo;
    state[id(c.x(), c.y(), c.z())] = 1;
  }
  std::vector<std::size_t> stack = {0};
  state[0] = 2;
  while (!stack.empty()) {
    const std::size_t i = stack.back();
    stack.pop_back();
    const int x = static_cast<int>(i % nx), y = static_cast<int>((i / nx) % ny), z = static_cast<int>(i / (nx * ny));
    const int nb[6][3] = {{x - 1, y, z}, {x + 1, y, z}, {x, y - 1, z}, {x, y + 1, z}, {x, y, z - 1}, {x, y, z + 1}};
    for (const auto& n : nb) {
      if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= static_cast<int>(nx) || n[1] >= static_cast<int>(ny) ||
          n[2] >= static_cast<int>(nz))
        continue;
      const std::size_t j = id(n[0], n[1], n[2]);
      if (state[j] == 0) state[j] = 2, stack.push_back(j);
    }
  }
  auto acc = domain.getAccessor();
  for (std::size_t z = 0; z < nz; ++z)
    for (std::size_t y = 0; y < ny; ++y)
      for (std::size_t x = 0; x < nx; ++x)
        if (state[id(x, y, z)] == 0) acc.setValueOn(lo + openvdb::Coord(x, y, z), true);
}

}  // namespace

OrientedPoints orientedPointsOf(const openvdb::FloatGrid& tsdf, const openvdb::FloatGrid& weight, float minWeight) {
  const TriMesh levelSet = levelSetMesh(tsdf);
  const openvdb::FloatGrid::ConstAccessor w = weight.getConstAccessor();
  openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> d(tsdf.getConstAccessor(),
                                                                                           tsdf.transform());
  const double h = 0.5 * tsdf.voxelSize()[0];
  OrientedPoints out;
  for (const Vec3f& p : levelSet.vertices) {
    // Observed: every corner of the cell holding the point.
    const openvdb::Vec3d u = weight.transform().worldToIndex(openvdb::Vec3d(p.x(), p.y(), p.z()));
    const openvdb::Coord c(static_cast<int>(std::floor(u.x())), static_cast<int>(std::floor(u.y())),
                           static_cast<int>(std::floor(u.z())));
    bool observed = true;
    for (int k = 0; k < 8 && observed; ++k) observed = w.getValue(c.offsetBy(k & 1, (k >> 1) & 1, (k >> 2) & 1)) >= minWeight;
    if (!observed) continue;
    Eigen::Vector3d g;
    for (int a = 0; a < 3; ++a) {
      openvdb::Vec3d e(0.0);
      e[a] = h;
      const openvdb::Vec3d x(p.x(), p.y(), p.z());
      g[a] = d.wsSample(x + e) - d.wsSample(x - e);
    }
    if (!(g.norm() > 0)) continue;
    out.points.push_back(p);
    out.normals.push_back(g.normalized().cast<float>());
  }
  return out;
}

TriMesh poissonSurface(const OrientedPoints& in, const PoissonParams& params, PoissonStats* stats) {
  if (in.points.size() != in.normals.size()) throw std::invalid_argument("poissonSurface: points and normals differ in count");
  if (in.points.size() < 100) throw std::invalid_argument("poissonSurface: fewer than 100 oriented points");
  if (params.depth < 2 || params.depth > 12 || params.bandCells < 1 || !(params.adaptivity >= 0 && params.adaptivity <= 1)) throw std::invalid_argument("poissonSurface: bad params");
  Eigen::AlignedBox3f bounds;
  for (std::size_t i = 0; i < in.points.size(); ++i) {
    if (!in.points[i].allFinite() || !in.normals[i].allFinite())
      throw std::invalid_argument("poissonSurface: a non-finite point or normal");
    bounds.extend(in.points[i]);
  }
  PoissonStats s;
  const auto t0 = std::chrono::steady_clock::now();
  const double side = bounds.sizes().maxCoeff();
  s.cellM = side / std::pow(2.0, params.depth);
  const auto xform = openvdb::math::Transform::createLinearTransform(s.cellM);
  // V: each normal splatted trilinearly, then a 3x3x3 mean.
  std::array<openvdb::FloatGrid::Ptr, 3> V;
  for (auto& g : V) g = openvdb::FloatGrid::create(0.0f), g->setTransform(xform);
  {
    std::array<openvdb::FloatGrid::Accessor, 3> acc = {V[0]->getAccessor(), V[1]->getAccessor(), V[2]->getAccessor()};
    for (std::size_t i = 0; i < in.points.size(); ++i) {
      const Vec3f& p = in.points[i];
      const openvdb::Vec3d u = xform->worldToIndex(openvdb::Vec3d(p.x(), p.y(), p.z()));
      const openvdb::Coord c(static_cast<int>(std::floor(u.x())), static_cast<int>(std::floor(u.y())),
                             static_cast<int>(std::floor(u.z())));
      const openvdb::Vec3d f = u - c.asVec3d();
      for (int k = 0; k < 8; ++k) {
        const int dx = k & 1, dy = (k >> 1) & 1, dz = (k >> 2) & 1;
        const double w = (dx ? f.x() : 1 - f.x()) * (dy ? f.y() : 1 - f.y()) * (dz ? f.z() : 1 - f.z());
        const openvdb::Coord q = c.offsetBy(dx, dy, dz);
        for (int a = 0; a < 3; ++a) acc[a].setValueOn(q, acc[a].getValue(q) + static_cast<float>(w * in.normals[i][a]));
      }
    }
  }
  for (auto& g : V) {
    openvdb::tools::dilateActiveValues(g->tree(), 1, openvdb::tools::NN_FACE_EDGE_VERTEX);
    openvdb::tools::Filter<openvdb::FloatGrid>(*g).mean(1);
  }
  // The domain: a band around the points and what it encloses.
  openvdb::BoolGrid domain(false);
  domain.setTransform(xform);
  domain.tree().topologyUnion(V[0]->tree());
  openvdb::tools::dilateActiveValues(domain.tree(), params.bandCells, openvdb::tools::NN_FACE_EDGE_VERTEX);
  fillEnclosed(domain);
  // b = -div V at every domain voxel (index space, central differences).
  openvdb::FloatTree source(0.0f);
  source.topologyUnion(domain.tree());
  {
    std::array<openvdb::FloatGrid::ConstAccessor, 3> acc = {V[0]->getConstAccessor(), V[1]->getConstAccessor(),
                                                            V[2]->getConstAccessor()};
    for (auto it = source.beginValueOn(); it; ++it) {
      const openvdb::Coord c = it.getCoord();
      double div = 0;
      for (int a = 0; a < 3; ++a) {
        openvdb::Coord e(0, 0, 0);
        e[a] = 1;
        div += 0.5 * (acc[a].getValue(c + e) - acc[a].getValue(c - e));
      }
      it.setValue(static_cast<float>(-div));
    }
  }
  s.domainVoxels = static_cast<int>(source.activeVoxelCount());
  s.splatS = secondsSince(t0);
  const auto t1 = std::chrono::steady_clock::now();
  openvdb::math::pcg::State state = openvdb::math::pcg::terminationDefaults<float>();
  state.iterations = params.maxIterations;
  state.relativeError = params.tolerance;
  const openvdb::FloatTree::Ptr chi = openvdb::tools::poisson::solve(source, state);
  s.iterations = state.iterations;
  s.residual = state.relativeError;
  s.solveS = secondsSince(t1);
  const auto t2 = std::chrono::steady_clock::now();
  // The iso-value: chi's mean at the points.
  openvdb::FloatGrid::Ptr chiGrid = openvdb::FloatGrid::create(chi);
  chiGrid->setTransform(xform);
  {
    openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sample(*chiGrid);
    double sum = 0;
    for (const Vec3f& p : in.points) sum += sample.wsSample(openvdb::Vec3d(p.x(), p.y(), p.z()));
    s.isoValue = sum / in.points.size();
  }
  s.indicator = chiGrid->deepCopy();
  // iso - chi: negative inside, the iso (chi = 0) outside the domain.
  for (auto it = chiGrid->tree().beginValueOn(); it; ++it) it.setValue(static_cast<float>(s.isoValue) - it.getValue());
  openvdb::tools::changeBackground(chiGrid->tree(), static_cast<float>(s.isoValue));
  const TriMesh levelSet = levelSetMesh(*chiGrid, params.adaptivity);
  if (levelSet.faces.empty()) throw std::runtime_error("poissonSurface: the indicator has no level set at its iso-value");
  TriMesh out = largestComponent(levelSet, &s.components);
  s.meshS = secondsSince(t2);
  if (stats) *stats = s;
  return out;
}

}  // namespace simulcap
