/// @file ClothContactSearch.cpp
/// @brief ClothContactCache's pair searches: the uniform grids of the reference boxes (per
/// layer), the full search over them, the brute-force search of grown primitives, and the
/// local search of moved primitives (the reaches and the bookkeeping: ClothContactCache.cpp).

#include <algorithm>
#include <cmath>
#include <limits>

#include "cloth/BodyCollision.h"
#include "cloth/CcdKernels.h"
#include "cloth/ClothContactCache.h"

namespace simulcap {
namespace {

/// The grids hold at most this many cells over all layers (coarser cells beyond): 4 bytes
/// per cell and grid for the CSR starts.
constexpr double kMaxGridCells = 4.0e6;
/// Smallest grid cell (m): a degenerate cloth (all edges ~0) still gets a finite grid.
constexpr float kMinGridCell = 1e-4f;
/// A grid over the cell limit gets cells this much larger until it fits.
constexpr float kGridCellGrowth = 1.5f;


}  // namespace

void ClothContactCache::fillGrid(LayerGrid& g, bool triangles) {
  const std::vector<char>& inGrid = triangles ? triangleInGrid_ : edgeInGrid_;
  const std::vector<Vec4f>& lo = triangles ? triLo_ : edgeLo_;
  const std::vector<Vec4f>& hi = triangles ? triHi_ : edgeHi_;
  const std::vector<float>& reach = triangles ? triangleReach_ : edgeReach_;
  const float half = 0.5f * params_.eta;
  fillLayerGrid(g, triangles ? topology_.triangleCount() : topology_.edgeCount(),
                [&](int it, int* c) {
                  // The box inflated by the item's reach and half of eta (the query adds
                  // the rest).
                  if (!inGrid[it] || !cellRange(lo[it], hi[it], reach[it] + half, c)) return -1;
                  const int v = triangles ? topology_.face(it)[0] : topology_.edgeVertex(it, 0);
                  return gridLayerOf(topology_.layer(v)) * gridCells_;
                });
}

void ClothContactCache::buildGrids() {
  const int nT = topology_.triangleCount(), nE = topology_.edgeCount();
  const float half = 0.5f * params_.eta;
  Vec4f lo = Vec4f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  bool any = false;
  double sumEdge = 0.0;
  int nEdge = 0;
  float maxPad = 0.0f;
  for (int t = 0; t < nT; ++t) {
    if (!triangleInGrid_[t]) continue;
    const float pad = triangleReach_[t] + half;
    lo = lo.cwiseMin(triLo_[t] - Vec4f::Constant(pad));
    hi = hi.cwiseMax(triHi_[t] + Vec4f::Constant(pad));
    maxPad = std::max(maxPad, pad);
    any = true;
  }
  for (int i = 0; i < nE; ++i) {
    if (!edgeInGrid_[i]) continue;
    const float pad = edgeReach_[i] + half;
    lo = lo.cwiseMin(edgeLo_[i] - Vec4f::Constant(pad));
    hi = hi.cwiseMax(edgeHi_[i] + Vec4f::Constant(pad));
    sumEdge += (edgeHi_[i] - edgeLo_[i]).norm();
    ++nEdge;
    any = true;
  }
  if (!any) {
    grid_ = GridFrame();
    gridCells_ = 1;
    for (LayerGrid* g : {&triangleGrid_, &edgeGrid_, &vertexGrid_}) {
      g->start.assign(gridLayerCount_ + 1, 0);
      g->items.clear();
    }
    return;
  }
  // Cells about the mean edge length plus the inflation: an item covers a few cells.
  float cell = std::max(static_cast<float>(nEdge > 0 ? sumEdge / nEdge : 0.0), 2.0f * maxPad);
  cell = std::max(cell, kMinGridCell);
  for (;;) {
    double cells = 1.0;
    for (int a = 0; a < 3; ++a) {
      grid_.dims[a] = static_cast<int>((hi[a] - lo[a]) / cell) + 1;
      cells *= grid_.dims[a];
    }
    if (cells * gridLayerCount_ <= kMaxGridCells) break;
    cell *= kGridCellGrowth;
  }
  grid_.invCell = 1.0f / cell;
  grid_.origin = lo.head<3>();
  gridCells_ = grid_.cellCount();
  fillGrid(triangleGrid_, true);
  fillGrid(edgeGrid_, false);
  fillVertexGrid();
}

void ClothContactCache::fillVertexGrid() {
  const float half = 0.5f * params_.eta;
  fillLayerGrid(vertexGrid_, static_cast<int>(reference_.size()), [&](int v, int* c) {
    if (!vertexInGrid_[v] || !cellRange(reference_[v], reference_[v], reach_[v] + half, c)) return -1;
    return gridLayerOf(topology_.layer(v)) * gridCells_;
  });
}

template <class CellsOf>
void ClothContactCache::fillLayerGrid(LayerGrid& g, int count, CellsOf&& cellsOf) {
  // Serial (one chunk): items in increasing order within a bucket.
  g.build(gridLayerCount_ * gridCells_, count, 1, [&](int it, auto&& emit) {
    int c[6];
    const int base = cellsOf(it, c);
    if (base >= 0) grid_.forEachCell(c, base, [&](int b) { emit(b, it); });
  });
}

void ClothContactCache::addVt(int p, int t, float d) {
  const Vec3i& f = topology_.face(t);
  const float* L = pathAtReference_.data();
  vtPairs_.push_back({p, f[0], f[1], f[2], d, {L[p], L[f[0]], L[f[1]], L[f[2]]}, t, 0});
}

void ClothContactCache::addEe(int e1, int e2, float d) {
  const int p = topology_.edgeVertex(e1, 0), q = topology_.edgeVertex(e1, 1);
  const int r = topology_.edgeVertex(e2, 0), s = topology_.edgeVertex(e2, 1);
  const float* L = pathAtReference_.data();
  eePairs_.push_back({p, q, r, s, d, {L[p], L[q], L[r], L[s]}, e1, e2, 0});
}

bool ClothContactCache::vtWithinReach(int p, int t, float& d) const {
  const Vec3i& f = topology_.face(t);
  const std::vector<Vec4f>& X = reference_;
  if (!pairAllowed(topology_.layer(p), topology_.layer(f[0]))) return false;
  const float lim = params_.eta + reach_[p] + triangleReach_[t];
  if (boxDistanceSquared(X[p], X[p], triLo_[t], triHi_[t]) > lim * lim) return false;
  if (topology_.selfNearVt(p, f)) return false;
  Vec3f w;
  const Vec3f xp = toVec3(X[p]);
  const Vec3f q = closestPointOnTriangle(xp, toVec3(X[f[0]]), toVec3(X[f[1]]), toVec3(X[f[2]]), w);
  const float d2 = (q - xp).squaredNorm();
  if (d2 > lim * lim) return false;
  d = std::sqrt(d2);
  return true;
}

bool ClothContactCache::eeWithinReach(int e1, int e2, float& d) const {
  const int p = topology_.edgeVertex(e1, 0), q = topology_.edgeVertex(e1, 1);
  const int r = topology_.edgeVertex(e2, 0), u = topology_.edgeVertex(e2, 1);
  const std::vector<Vec4f>& X = reference_;
  if (!pairAllowed(topology_.layer(p), topology_.layer(r))) return false;
  const float lim = params_.eta + edgeReach_[e1] + edgeReach_[e2];
  if (boxDistanceSquared(edgeLo_[e1], edgeHi_[e1], edgeLo_[e2], edgeHi_[e2]) > lim * lim) return false;
  if (topology_.selfNearEe(p, q, r, u)) return false;
  float a, b;
  const float d2 = segmentSegmentClosest(toVec3(X[p]), toVec3(X[q]), toVec3(X[r]), toVec3(X[u]), a, b);
  if (d2 > lim * lim) return false;
  d = std::sqrt(d2);
  return true;
}

void ClothContactCache::searchGrids() {
  const int n = static_cast<int>(reference_.size());
  const int nT = topology_.triangleCount(), nE = topology_.edgeCount();
  const float eta = params_.eta, half = 0.5f * eta;
  const bool self = params_.selfCollision;
  const std::vector<Vec4f>& X = reference_;
  int c[6];
  // Vertex-triangle: every vertex in the grids against the other layers' triangle lists.
  for (int p = 0; p < n; ++p) {
    if (grown_[p]) continue;
    if (!vertexInGrid_[p] || !cellRange(X[p], X[p], reach_[p] + half, c)) continue;
    const Vec3f xp = toVec3(X[p]);
    const int lp = topology_.layer(p);
    const int mark = ++visitSerial_;
    if (self) markNear(p, -1);
    for (int gl = 0; gl < gridLayerCount_; ++gl) {
      if (gridLayerCount_ > 1 && !pairAllowed(lp, gl)) continue;
      grid_.forEachCell(c, gl * gridCells_, [&](int b) {
        for (int i = triangleGrid_.start[b]; i < triangleGrid_.start[b + 1]; ++i) {
          const int t = triangleGrid_.items[i];
          if (visitStamp_[t] == mark) continue;
          visitStamp_[t] = mark;
          const Vec3i& f = topology_.face(t);
          if (!pairAllowed(lp, topology_.layer(f[0]))) continue;
          const float lim = eta + reach_[p] + triangleReach_[t];
          if (boxDistanceSquared(X[p], X[p], triLo_[t], triHi_[t]) > lim * lim) continue;
          if (self && (nearMarked(f[0]) || nearMarked(f[1]) || nearMarked(f[2]))) continue;
          Vec3f w;
          const Vec3f q = closestPointOnTriangle(xp, toVec3(X[f[0]]), toVec3(X[f[1]]),
                                                 toVec3(X[f[2]]), w);
          const float d2 = (q - xp).squaredNorm();
          if (d2 <= lim * lim) addVt(p, t, std::sqrt(d2));
        }
      });
    }
  }
  // Edge-edge: every edge in the grids against the higher layers' edge lists (each pair once).
  for (int e1 = 0; e1 < nE; ++e1) {
    if (!edgeInGrid_[e1] || !cellRange(edgeLo_[e1], edgeHi_[e1], edgeReach_[e1] + half, c)) continue;
    const int p = topology_.edgeVertex(e1, 0), q = topology_.edgeVertex(e1, 1);
    const int l1 = topology_.layer(p);
    const int mark = ++visitSerial_;
    if (self) markNear(p, q);
    for (int gl = gridLayerCount_ > 1 ? l1 : 0; gl < gridLayerCount_; ++gl) {
      if (gridLayerCount_ > 1 && gl == l1 && !self) continue;
      grid_.forEachCell(c, gl * gridCells_, [&](int b) {
        for (int i = edgeGrid_.start[b]; i < edgeGrid_.start[b + 1]; ++i) {
          const int e2 = edgeGrid_.items[i];
          if (visitStamp_[nT + e2] == mark) continue;
          visitStamp_[nT + e2] = mark;
          const int r = topology_.edgeVertex(e2, 0), u = topology_.edgeVertex(e2, 1);
          const int l2 = topology_.layer(r);
          if (l2 < l1 || (l2 == l1 && (!self || e2 <= e1))) continue;  // each pair once
          const float lim = eta + edgeReach_[e1] + edgeReach_[e2];
          if (boxDistanceSquared(edgeLo_[e1], edgeHi_[e1], edgeLo_[e2], edgeHi_[e2]) > lim * lim) continue;
          if (self && (nearMarked(r) || nearMarked(u))) continue;
          float a, bb;
          const float d2 = segmentSegmentClosest(toVec3(X[p]), toVec3(X[q]), toVec3(X[r]),
                                                 toVec3(X[u]), a, bb);
          if (d2 <= lim * lim) addEe(e1, e2, std::sqrt(d2));
        }
      });
    }
  }
}

void ClothContactCache::searchGrownPrimitives() {
  const int n = static_cast<int>(reference_.size());
  const int nT = topology_.triangleCount(), nE = topology_.edgeCount();
  float d;
  for (int p = 0; p < n; ++p) {
    if (!grown_[p]) continue;
    for (int t = 0; t < nT; ++t) {
      if (vtWithinReach(p, t, d)) addVt(p, t, d);
    }
  }
  for (int t = 0; t < nT; ++t) {
    if (!triangleGrown_[t]) continue;
    for (int p = 0; p < n; ++p) {  // grown vertices were paired with every triangle above
      if (!grown_[p] && vtWithinReach(p, t, d)) addVt(p, t, d);
    }
  }
  for (int e1 = 0; e1 < nE; ++e1) {
    if (!edgeGrown_[e1]) continue;
    for (int e2 = 0; e2 < nE; ++e2) {
      if (e2 == e1 || (edgeGrown_[e2] && e2 < e1)) continue;  // each grown pair once
      if (eeWithinReach(e1, e2, d)) addEe(std::min(e1, e2), std::max(e1, e2), d);
    }
  }
}

void ClothContactCache::searchMovedPrimitives() {
  // New pairs in the reference configuration; the grids hold the search's boxes, which
  // the moved primitives left by at most the budget, inflated by the search's reaches,
  // which local growth exceeds by at most localReachGrowth_: queries grow by both.
  const float half = 0.5f * params_.eta;
  const float extra = params_.localBudget + localReachGrowth_;
  const int nT = topology_.triangleCount();
  int c[6];
  auto visit = [&](const LayerGrid& g, int layer, const Vec4f& lo, const Vec4f& hi, float pad,
                   auto&& fn) {
    if (!cellRange(lo, hi, pad, c)) return;
    ++visitSerial_;
    for (int gl = 0; gl < gridLayerCount_; ++gl) {
      if (gridLayerCount_ > 1 && !pairAllowed(layer, gl)) continue;
      grid_.forEachCell(c, gl * gridCells_, [&](int b) {
        for (int i = g.start[b]; i < g.start[b + 1]; ++i) fn(g.items[i]);
      });
    }
  };
  float d;
  for (int p : localVertices_) {  // moved vertex against all triangles
    visit(triangleGrid_, topology_.layer(p), reference_[p], reference_[p],
          reach_[p] + half + extra, [&](int t) {
            if (visitStamp_[t] == visitSerial_) return;
            visitStamp_[t] = visitSerial_;
            if (vtWithinReach(p, t, d)) addVt(p, t, d);
          });
  }
  for (int t : localTriangles_) {  // moved triangle against the vertices that did not move
    if (!triangleInGrid_[t]) continue;
    visit(vertexGrid_, topology_.layer(topology_.face(t)[0]), triLo_[t], triHi_[t],
          triangleReach_[t] + half + extra, [&](int p) {
            if (localVertexMark_[p] || vertexVisitStamp_[p] == visitSerial_) return;
            vertexVisitStamp_[p] = visitSerial_;
            if (vtWithinReach(p, t, d)) addVt(p, t, d);
          });
  }
  for (int e1 : localEdges_) {  // moved edge against all edges (moved pairs once)
    if (!edgeInGrid_[e1]) continue;
    visit(edgeGrid_, topology_.layer(topology_.edgeVertex(e1, 0)), edgeLo_[e1], edgeHi_[e1],
          edgeReach_[e1] + half + extra, [&](int e2) {
            if (e2 == e1 || visitStamp_[nT + e2] == visitSerial_) return;
            visitStamp_[nT + e2] = visitSerial_;
            if (localEdgeMark_[e2] && e2 < e1) return;
            if (eeWithinReach(e1, e2, d)) addEe(e1, e2, d);
          });
  }
  for (int v : localVertices_) localVertexMark_[v] = 0;
  for (int t : localTriangles_) localTriangleMark_[t] = 0;
  for (int e : localEdges_) localEdgeMark_[e] = 0;
}

}  // namespace simulcap
