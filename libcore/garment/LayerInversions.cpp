#include "garment/LayerInversions.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <vector>

#include "cloth/BodyCollision.h"
#include "cloth/CcdKernels.h"
#include "cloth/ClothSolver.h"

namespace simulcap {
namespace {

/// The triangle grid has at most this many cells (coarser cells beyond).
constexpr double kMaxCells = 2.0e6;
/// A grid over the limit gets cells this much larger until it fits.
constexpr float kCellGrowth = 1.5f;
/// Cells are max(depth, longest edge) plus this (m): never 0.
constexpr float kCellSlack = 1e-6f;

/// Triangles in a uniform grid over their boxes at the current positions (CSR).
struct TriangleGrid {
  Vec4f origin = Vec4f::Zero();
  float inv = 1.0f;
  int dims[3] = {1, 1, 1};
  std::vector<int> start, items;
  std::vector<Vec4f> lo, hi;  ///< the triangles' boxes
  int cellOf(float x, int a) const {
    return std::clamp(static_cast<int>((x - origin[a]) * inv), 0, dims[a] - 1);
  }
  int index(int x, int y, int z) const { return (z * dims[1] + y) * dims[0] + x; }

  void build(const std::vector<Vec4f>& X, const std::vector<Vec3i>& faces, float minCell) {
    const int n = static_cast<int>(X.size()), nT = static_cast<int>(faces.size());
    Vec4f gmax = X[0];
    origin = X[0];
    for (int v = 0; v < n; ++v) origin = origin.cwiseMin(X[v]), gmax = gmax.cwiseMax(X[v]);
    float cell = minCell;
    for (;;) {
      double cells = 1.0;
      for (int a = 0; a < 3; ++a) cells *= (dims[a] = static_cast<int>((gmax[a] - origin[a]) / cell) + 1);
      if (cells <= kMaxCells) break;
      cell *= kCellGrowth;
    }
    inv = 1.0f / cell;
    const int nCells = dims[0] * dims[1] * dims[2];
    lo.resize(nT);
    hi.resize(nT);
    start.assign(nCells + 1, 0);
    std::vector<int> cursor;
    for (int pass = 0; pass < 2; ++pass) {
      if (pass == 1) {
        for (int c = 0; c < nCells; ++c) start[c + 1] += start[c];
        items.resize(start[nCells]);
        cursor.assign(start.begin(), start.end() - 1);
      }
      for (int t = 0; t < nT; ++t) {
        const Vec3i& f = faces[t];
        if (pass == 0) {
          lo[t] = X[f[0]].cwiseMin(X[f[1]]).cwiseMin(X[f[2]]);
          hi[t] = X[f[0]].cwiseMax(X[f[1]]).cwiseMax(X[f[2]]);
        }
        for (int z = cellOf(lo[t][2], 2); z <= cellOf(hi[t][2], 2); ++z)
          for (int y = cellOf(lo[t][1], 1); y <= cellOf(hi[t][1], 1); ++y)
            for (int x = cellOf(lo[t][0], 0); x <= cellOf(hi[t][0], 0); ++x) {
              const int c = index(x, y, z);
              if (pass == 0) ++start[c + 1];
              else items[cursor[c]++] = t;
            }
      }
    }
  }
};

}  // namespace

int resolveLayerInversions(ClothSolver& s, const ClothLayerTopology& topology, float eta,
                           float layerOrderMinCos, float depth, int iterations) {
  std::vector<Vec4f>& X = s.state().x;
  const int n = s.vertexCount(), nT = topology.triangleCount();
  if (n == 0 || nT == 0 || (topology.layerCount() < 2)) return 0;
  float maxEdge = 0.0f;
  for (int e = 0; e < topology.edgeCount(); ++e) {
    maxEdge = std::max(maxEdge, (X[topology.edgeVertex(e, 0)] - X[topology.edgeVertex(e, 1)]).norm());
  }
  TriangleGrid grid;
  std::vector<int> stamp(nT, -1);
  int moves = 0;
  for (int it = 0; it < iterations; ++it) {
    grid.build(X, topology.faces(), std::max(depth, maxEdge) + kCellSlack);
    std::fill(stamp.begin(), stamp.end(), -1);
    int movedNow = 0;
    for (int p = 0; p < n; ++p) {
      // The closest triangle of another layer within depth (ties: the lowest index).
      const Vec3f xp = toVec3(X[p]);
      float best = depth * depth;
      int bestT = -1;
      Vec3f bestW = Vec3f::Zero(), bestQ = Vec3f::Zero();
      for (int z = grid.cellOf(xp[2] - depth, 2); z <= grid.cellOf(xp[2] + depth, 2); ++z)
        for (int y = grid.cellOf(xp[1] - depth, 1); y <= grid.cellOf(xp[1] + depth, 1); ++y)
          for (int x = grid.cellOf(xp[0] - depth, 0); x <= grid.cellOf(xp[0] + depth, 0); ++x) {
            const int c = grid.index(x, y, z);
            for (int i = grid.start[c]; i < grid.start[c + 1]; ++i) {
              const int t = grid.items[i];
              if (stamp[t] == p) continue;
              stamp[t] = p;
              const Vec3i& f = topology.face(t);
              if (topology.layer(f[0]) == topology.layer(p)) continue;
              if (boxDistanceSquared(X[p], X[p], grid.lo[t], grid.hi[t]) > best) continue;
              Vec3f w;
              const Vec3f q = closestPointOnTriangle(xp, toVec3(X[f[0]]), toVec3(X[f[1]]),
                                                     toVec3(X[f[2]]), w);
              const float d2 = (q - xp).squaredNorm();
              if (d2 < best || (d2 == best && bestT >= 0 && t < bestT)) {
                best = d2, bestT = t, bestW = w, bestQ = q;
              }
            }
          }
      if (bestT < 0) continue;
      const Vec3i& f = topology.face(bestT);
      // The closest feature and its (pseudo-)normal; none on the other garment's border.
      Vec3f nrm;
      int zeros = 0, zk = -1, corner = -1;
      for (int k = 0; k < 3; ++k) {
        if (bestW[k] <= 0.0f) ++zeros, zk = k;
        if (bestW[k] >= 1.0f) corner = f[k];
      }
      if (corner >= 0) {
        if (topology.isBorderVertex(corner)) continue;
        nrm = topology.vertexNormal(X, corner);
      } else if (zeros == 1) {
        const int e = topology.edgeId(f[(zk + 1) % 3], f[(zk + 2) % 3]);
        if (e < 0 || topology.edgeFace(e, 1) < 0) continue;
        nrm = topology.edgeNormal(X, e);
      } else {
        nrm = toVec3(X[f[1]] - X[f[0]]).cross(toVec3(X[f[2]] - X[f[0]])).normalized();
      }
      if (!(nrm.squaredNorm() > 0.0f)) continue;
      if (!(topology.vertexNormal(X, p).dot(nrm) > layerOrderMinCos)) continue;  // not stacked
      const float d = (xp - bestQ).dot(nrm);
      if (topology.layer(p) > topology.layer(f[0])) {
        if (d >= eta) continue;
        X[p] += toVec4((eta - d) * nrm);  // the upper vertex goes out
      } else {
        if (d <= -eta) continue;
        for (int k = 0; k < 3; ++k) X[f[k]] += toVec4((d + eta) * nrm);  // the upper triangle
      }
      ++movedNow;
    }
    moves += movedNow;
    if (movedNow == 0) break;
  }
  return moves;
}

}  // namespace simulcap
