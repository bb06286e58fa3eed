#include "cloth/BodyCollision.h"

// The body collider's spatial part: the closest point on a triangle, the per-frame grid of
// swept triangle boxes and the exact closest-triangle search over it (BodyCollision.h).

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "cloth/ClothParallel.h"

namespace simulcap {

Vec3f closestPointOnTriangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c,
                             Vec3f& bary) {
  const Vec3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0f && d2 <= 0.0f) return bary = Vec3f(1, 0, 0), a;
  const Vec3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0f && d4 <= d3) return bary = Vec3f(0, 1, 0), b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0f && d1 >= 0.0f && d3 <= 0.0f) {
    const float w = d1 / (d1 - d3);
    return bary = Vec3f(1 - w, w, 0), a + w * ab;
  }
  const Vec3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0f && d5 <= d6) return bary = Vec3f(0, 0, 1), c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0f && d2 >= 0.0f && d6 <= 0.0f) {
    const float w = d2 / (d2 - d6);
    return bary = Vec3f(1 - w, 0, w), a + w * ac;
  }
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0.0f && (d4 - d3) >= 0.0f && (d5 - d6) >= 0.0f) {
    const float w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return bary = Vec3f(0, 1 - w, w), b + w * (c - b);
  }
  const float denom = 1.0f / (va + vb + vc);
  const float v = vb * denom, w = vc * denom;
  bary = Vec3f(1 - v - w, v, w);
  return a + v * ab + w * ac;
}

void BodyCollider::buildGrid() {
  // The grid holds each triangle's box swept over the frame in the frame translating with
  // the body's mean displacement T (it contains the triangle at every alpha, less alpha
  // T), in cells of about the search radius: a triangle sits in few cells unless it moves
  // fast relative to the whole body, so the cost of a query follows the motion near it.
  // Queries at alpha look up p - alpha T; distances do not change under the translation.
  // The body's common translation over the frame T (the mean displacement) and the
  // largest displacement beyond it: a vertex with no triangle within searchRadius +
  // thickness + that residual, moving less than searchRadius relative to the translating
  // frame (x - alpha T), stays beyond thickness from every triangle during the frame. A
  // walking body moves ~4.5 cm per frame, mostly the common translation.
  //
  // Every pass runs over kGridChunks fixed index ranges in parallel and merges them in
  // chunk order, so the grid (entries in increasing triangle order within a cell) is the
  // same for any thread count.
  const int nv = static_cast<int>(cur_.size());
  const int nTri = static_cast<int>(faces_.size());
  auto chunkBegin = [](int n, int c) { return cloth_parallel::partBegin(n, c, kGridChunks); };
  auto forChunks = [](const auto& f) {
    tbb::parallel_for(tbb::blocked_range<int>(0, kGridChunks, 1),
                      [&](const tbb::blocked_range<int>& r) {
                        for (int c = r.begin(); c != r.end(); ++c) f(c);
                      });
  };
  std::array<Eigen::Vector3d, kGridChunks> sums;
  forChunks([&](int c) {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (int j = chunkBegin(nv, c); j < chunkBegin(nv, c + 1); ++j)
      m += (cur_[j] - prev_[j]).cast<double>();
    sums[c] = m;
  });
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& m : sums) mean += m;
  translation_ = (mean / static_cast<double>(std::max(1, nv))).cast<float>();
  struct Bounds {
    float maxMove;
    Vec3f lo, hi;
  };
  std::array<Bounds, kGridChunks> bounds;
  forChunks([&](int c) {
    Bounds b{0.0f, Vec3f::Constant(std::numeric_limits<float>::max()),
             Vec3f::Constant(-std::numeric_limits<float>::max())};
    for (int j = chunkBegin(nv, c); j < chunkBegin(nv, c + 1); ++j) {
      b.maxMove = std::max(b.maxMove, (cur_[j] - prev_[j] - translation_).norm());
      b.lo = b.lo.cwiseMin(prev_[j]).cwiseMin(cur_[j] - translation_);
      b.hi = b.hi.cwiseMax(prev_[j]).cwiseMax(cur_[j] - translation_);
    }
    bounds[c] = b;
  });
  float maxMove = 0.0f;
  Vec3f lo = bounds[0].lo, hi = bounds[0].hi;
  for (const Bounds& b : bounds) {  // max and min do not depend on the order
    maxMove = std::max(maxMove, b.maxMove);
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
  cutoff_ = params_.searchRadius + params_.thickness + maxMove;
  // Cells of twice the discovery reach rho = thickness + searchRadius: everything within
  // rho of a point lies in its cell's 3 x 3 x 3 neighbourhood (whose part bits are one
  // lookup, cellPartsNear_), and a triangle falls into few cells; fewer than ~2M cells.
  cellSize_ = std::max(2.0f * (params_.thickness + params_.searchRadius), 1e-3f);
  const Vec3f ext = hi - lo;
  for (;;) {
    double cells = 1.0;
    for (int a = 0; a < 3; ++a) {
      grid_.dims[a] = std::max(1, static_cast<int>(std::ceil(ext[a] / cellSize_)) + 1);
      cells *= grid_.dims[a];
    }
    if (cells <= 2.0e6) break;
    cellSize_ *= 1.5f;
  }
  grid_.invCell = 1.0f / cellSize_;
  grid_.origin = lo;
  const int nCells = grid_.cellCount();
  triCells_.resize(6 * static_cast<std::size_t>(nTri));
  triFrame_.resize(nTri);
  // Per chunk of triangles: their frames and cell ranges, and its part boxes.
  chunkPartLo_.assign(static_cast<std::size_t>(kGridChunks) * partCount_,
                      Vec3f::Constant(std::numeric_limits<float>::max()));
  chunkPartHi_.assign(chunkPartLo_.size(), Vec3f::Constant(-std::numeric_limits<float>::max()));
  forChunks([&](int c) {
    Vec3f* pLo = chunkPartLo_.data() + static_cast<std::size_t>(c) * partCount_;
    Vec3f* pHi = chunkPartHi_.data() + static_cast<std::size_t>(c) * partCount_;
    for (int t = chunkBegin(nTri, c); t < chunkBegin(nTri, c + 1); ++t) {
      const Vec3i& f = faces_[t];
      TriangleFrame& tf = triFrame_[t];
      tf.a0 = prev_[f[0]], tf.b0 = prev_[f[1]], tf.c0 = prev_[f[2]];
      tf.a1 = cur_[f[0]], tf.b1 = cur_[f[1]], tf.c1 = cur_[f[2]];
      tf.lo0 = tf.a0.cwiseMin(tf.b0).cwiseMin(tf.c0);
      tf.hi0 = tf.a0.cwiseMax(tf.b0).cwiseMax(tf.c0);
      // The end box in the frame translating with T (the grid and the box tests live
      // there: a triangle at alpha, less alpha T, lies between the start box and this one).
      tf.lo1 = tf.a1.cwiseMin(tf.b1).cwiseMin(tf.c1) - translation_;
      tf.hi1 = tf.a1.cwiseMax(tf.b1).cwiseMax(tf.c1) - translation_;
      const Vec3f bl = tf.lo0.cwiseMin(tf.lo1);
      const Vec3f bh = tf.hi0.cwiseMax(tf.hi1);
      pLo[facePart_[t]] = pLo[facePart_[t]].cwiseMin(bl);
      pHi[facePart_[t]] = pHi[facePart_[t]].cwiseMax(bh);
      int* cl = &triCells_[6 * t];
      for (int a = 0; a < 3; ++a)
        cl[a] = grid_.clampedCell(bl[a], a), cl[3 + a] = grid_.clampedCell(bh[a], a);
    }
  });
  partLo_.assign(partCount_, Vec3f::Constant(std::numeric_limits<float>::max()));
  partHi_.assign(partCount_, Vec3f::Constant(-std::numeric_limits<float>::max()));
  for (int c = 0; c < kGridChunks; ++c) {
    for (int p = 0; p < partCount_; ++p) {
      partLo_[p] = partLo_[p].cwiseMin(chunkPartLo_[static_cast<std::size_t>(c) * partCount_ + p]);
      partHi_[p] = partHi_[p].cwiseMax(chunkPartHi_[static_cast<std::size_t>(c) * partCount_ + p]);
    }
  }
  // The cell lists: every triangle's entry in the cells of its swept box, triangles in
  // increasing order within a cell.
  cells_.build(nCells, nTri, kGridChunks, [&](int t, auto&& emit) {
    const TriangleFrame& tf = triFrame_[t];
    CellEntry e;
    for (int a = 0; a < 3; ++a) {
      e.lo[a] = std::min(tf.lo0[a], tf.lo1[a]);
      e.hi[a] = std::max(tf.hi0[a], tf.hi1[a]);
    }
    e.tri = t;
    e.part = static_cast<unsigned short>(facePart_[t] & 31);
    e.rest = 0;
    grid_.forEachCell(&triCells_[6 * t], 0, [&](int cell) { emit(cell, e); });
  });
  // Part bits per cell, then those of each cell's 3 x 3 x 3 neighbourhood (three separable
  // dilations, each parallel over z slabs).
  cellParts_.resize(nCells);
  cellPartsNear_.resize(nCells);
  fillMask_.resize(nCells);
  const int nx = grid_.dims[0], ny = grid_.dims[1], nz = grid_.dims[2];
  auto forSlabs = [&](const auto& f) {
    tbb::parallel_for(tbb::blocked_range<int>(0, nz, 1), [&](const tbb::blocked_range<int>& r) {
      for (int z = r.begin(); z != r.end(); ++z) f(z);
    });
  };
  forSlabs([&](int z) {
    for (int cell = z * nx * ny; cell < (z + 1) * nx * ny; ++cell) {
      CellEntry* first = cells_.items.data() + cells_.start[cell];
      CellEntry* last = cells_.items.data() + cells_.start[cell + 1];
      // Group by part, keeping the triangle order within a part (a deterministic order);
      // a body whose faces come part by part is grouped already (no sort, no allocation).
      auto byPart = [](const CellEntry& a, const CellEntry& b) { return a.part < b.part; };
      if (!std::is_sorted(first, last, byPart)) std::stable_sort(first, last, byPart);
      unsigned bits = 0u;
      for (CellEntry* e = last; e != first;) {  // from the back: the rest of each group
        --e;
        const bool groupEnd = e + 1 == last || e[1].part != e->part;
        e->rest = groupEnd ? 0 : static_cast<unsigned short>(std::min(65535, e[1].rest + 1));
        bits |= e->partBit();
      }
      cellParts_[cell] = bits;
    }
  });
  unsigned* a = cellParts_.data();  // source of the next dilation
  unsigned* b = fillMask_.data();   // its destination
  forSlabs([&](int z) {  // along x
    for (int y = 0; y < ny; ++y) {
      const int row = (z * ny + y) * nx;
      for (int x = 0; x < nx; ++x) {
        unsigned m = a[row + x];
        if (x > 0) m |= a[row + x - 1];
        if (x + 1 < nx) m |= a[row + x + 1];
        b[row + x] = m;
      }
    }
  });
  std::swap(a, b);
  b = cellPartsNear_.data();
  forSlabs([&](int z) {  // along y
    for (int y = 0; y < ny; ++y) {
      const int row = (z * ny + y) * nx;
      for (int x = 0; x < nx; ++x) {
        unsigned m = a[row + x];
        if (y > 0) m |= a[row - nx + x];
        if (y + 1 < ny) m |= a[row + nx + x];
        b[row + x] = m;
      }
    }
  });
  a = cellPartsNear_.data();
  b = fillMask_.data();
  forSlabs([&](int z) {  // along z
    const int slab = nx * ny;
    for (int i = z * slab; i < (z + 1) * slab; ++i) {
      unsigned m = a[i];
      if (z > 0) m |= a[i - slab];
      if (z + 1 < nz) m |= a[i + slab];
      b[i] = m;
    }
  });
  cellPartsNear_.swap(fillMask_);
}

int BodyCollider::search(const Vec3f& p, float alpha, Vec3f& bary, int hint) const {
  // The closest triangle of the body at alpha within the cutoff (ties: the lower index).
  // A triangle closer than r to p at any alpha has its swept box within r of p, so only
  // the cells there need a visit. The hint's distance (usually a few millimetres: last
  // frame's triangle) makes that region small; it never changes the result, only how
  // much is visited.
  int best = -1;
  float bestD2 = cutoff_ * cutoff_;
  const float beta = 1.0f - alpha;
  auto test = [&](int t) {
    const TriangleFrame& tf = triFrame_[t];
    Vec3f b;
    // The same arithmetic as bodyVertex: (1 - alpha) B0 + alpha B1.
    const Vec3f q = closestPointOnTriangle(p, beta * tf.a0 + alpha * tf.a1,
                                           beta * tf.b0 + alpha * tf.b1,
                                           beta * tf.c0 + alpha * tf.c1, b);
    const float d2 = (q - p).squaredNorm();
    if (d2 < bestD2 || (d2 == bestD2 && (best < 0 || t < best))) bestD2 = d2, best = t, bary = b;
  };
  if (hint >= 0) test(hint);
  const float reach = std::sqrt(bestD2);
  const Vec3f pm = p - alpha * translation_;  // p in the translating frame of the grid
  int range[6];
  if (!grid_.cellRange(pm, pm, reach, range)) return best;
  grid_.forEachCell(range, 0, [&](int c) {
    for (int i = cells_.start[c]; i < cells_.start[c + 1]; ++i) {
      const CellEntry& e = cells_.items[i];
      if (e.tri == best) continue;
      // Lower bounds of the distance from p to triangle t at alpha (strictly farther
      // than the best so far: skip; ties are still tested). First the swept box (read
      // in sequence from the cell)...
      float d2 = 0.0f;
      for (int a = 0; a < 3; ++a) {
        const float g = std::max({e.lo[a] - pm[a], pm[a] - e.hi[a], 0.0f});
        d2 += g * g;
      }
      if (d2 > bestD2) continue;
      // ...then the box at alpha, inside the interpolation of the start and end boxes.
      if (alpha > 0.0f) {
        const TriangleFrame& tf = triFrame_[e.tri];
        const Vec3f lo = beta * tf.lo0 + alpha * tf.lo1, hi = beta * tf.hi0 + alpha * tf.hi1;
        const Vec3f below = (lo - pm).cwiseMax(0.0f), above = (pm - hi).cwiseMax(0.0f);
        if ((below + above).squaredNorm() > bestD2 * 1.0001f + 1e-12f) continue;
      }
      test(e.tri);
    }
  });
  return best;
}

float BodyCollider::sweptBoxDistanceSq(int t, const Vec3f& pm) const {
  const TriangleFrame& tf = triFrame_[t];
  const Vec3f lo = tf.lo0.cwiseMin(tf.lo1), hi = tf.hi0.cwiseMax(tf.hi1);
  return ((lo - pm).cwiseMax(0.0f) + (pm - hi).cwiseMax(0.0f)).squaredNorm();
}

}  // namespace simulcap
