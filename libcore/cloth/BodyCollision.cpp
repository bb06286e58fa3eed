#include "cloth/BodyCollision.h"

#include <tbb/blocked_range.h>

#include <Eigen/Geometry>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "base/Error.h"
#include "cloth/ClothSolver.h"
#include "config/Config.h"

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

BodyCollisionParams BodyCollisionParams::fromConfig(const Config& config) {
  BodyCollisionParams p;
  p.thickness = config.get<float>("cloth.collision.thickness_m");
  p.searchRadius = config.get<float>("cloth.collision.search_radius_m");
  p.friction = config.get<float>("cloth.collision.friction");
  auto check = [](const char* key, float v, bool positive) {
    if (!std::isfinite(v) || v < 0.0f || (positive && v == 0.0f)) {
      throw UsageError(std::string("config: ") + key + " must be " + (positive ? "> 0" : ">= 0") +
                       ", got " + std::to_string(v));
    }
  };
  check("cloth.collision.thickness_m", p.thickness, false);
  check("cloth.collision.search_radius_m", p.searchRadius, true);
  check("cloth.collision.friction", p.friction, false);
  return p;
}

BodyCollider::BodyCollider(std::vector<Vec3i> faces, const std::vector<Vec3f>& positions,
                           BodyCollisionParams params)
    : faces_(std::move(faces)), prev_(positions), cur_(positions), params_(params) {
  const int n = static_cast<int>(positions.size());
  for (const Vec3i& f : faces_) {
    for (int k = 0; k < 3; ++k) {
      if (f[k] < 0 || f[k] >= n) throw std::invalid_argument("BodyCollider: bad face index");
    }
  }
  if (faces_.empty()) throw std::invalid_argument("BodyCollider: no faces");
}

void BodyCollider::setBodyPositions(const std::vector<Vec3f>& positions) {
  if (positions.size() != cur_.size()) {
    throw std::invalid_argument("BodyCollider::setBodyPositions: size mismatch");
  }
  prev_.swap(cur_);
  cur_ = positions;  // same size: reuses the capacity
}

void BodyCollider::bodyAt(float alpha, std::vector<Vec3f>& out) const {
  out.resize(cur_.size());
  for (std::size_t j = 0; j < cur_.size(); ++j) out[j] = bodyVertex(static_cast<int>(j), alpha);
}

int BodyCollider::contactCount() const {
  return static_cast<int>(std::count_if(tri_.begin(), tri_.end(), [](int t) { return t >= 0; }));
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
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t j = 0; j < cur_.size(); ++j) mean += (cur_[j] - prev_[j]).cast<double>();
  translation_ = (mean / static_cast<double>(std::max<std::size_t>(1, cur_.size()))).cast<float>();
  float maxMove = 0.0f;
  Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (std::size_t j = 0; j < cur_.size(); ++j) {
    maxMove = std::max(maxMove, (cur_[j] - prev_[j] - translation_).norm());
    lo = lo.cwiseMin(prev_[j]).cwiseMin(cur_[j] - translation_);
    hi = hi.cwiseMax(prev_[j]).cwiseMax(cur_[j] - translation_);
  }
  cutoff_ = params_.searchRadius + params_.thickness + maxMove;
  // Cells of about the search radius (a query with a cached contact visits a handful),
  // fewer than ~2M cells.
  cellSize_ = std::max(params_.searchRadius, 1e-3f);
  const Vec3f ext = hi - lo;
  for (;;) {
    double cells = 1.0;
    for (int a = 0; a < 3; ++a) {
      dims_[a] = std::max(1, static_cast<int>(std::ceil(ext[a] / cellSize_)) + 1);
      cells *= dims_[a];
    }
    if (cells <= 2.0e6) break;
    cellSize_ *= 1.5f;
  }
  invCell_ = 1.0f / cellSize_;
  gridMin_ = lo;
  const int nCells = dims_[0] * dims_[1] * dims_[2];
  const int nTri = static_cast<int>(faces_.size());
  triCellLo_.resize(3 * nTri);
  triCellHi_.resize(3 * nTri);
  triFrame_.resize(nTri);
  cellStart_.assign(nCells + 1, 0);
  auto cellOf = [&](float x, int a) {
    return std::clamp(static_cast<int>((x - gridMin_[a]) * invCell_), 0, dims_[a] - 1);
  };
  for (int t = 0; t < nTri; ++t) {
    const Vec3i& f = faces_[t];
    TriangleFrame& tf = triFrame_[t];
    tf.a0 = prev_[f[0]], tf.b0 = prev_[f[1]], tf.c0 = prev_[f[2]];
    tf.a1 = cur_[f[0]], tf.b1 = cur_[f[1]], tf.c1 = cur_[f[2]];
    tf.lo0 = tf.a0.cwiseMin(tf.b0).cwiseMin(tf.c0);
    tf.hi0 = tf.a0.cwiseMax(tf.b0).cwiseMax(tf.c0);
    // The end box in the frame translating with T (the grid and the box tests live there:
    // a triangle at alpha, less alpha T, lies between the start box and this one).
    tf.lo1 = tf.a1.cwiseMin(tf.b1).cwiseMin(tf.c1) - translation_;
    tf.hi1 = tf.a1.cwiseMax(tf.b1).cwiseMax(tf.c1) - translation_;
    const Vec3f bl = tf.lo0.cwiseMin(tf.lo1);
    const Vec3f bh = tf.hi0.cwiseMax(tf.hi1);
    for (int a = 0; a < 3; ++a) {
      triCellLo_[3 * t + a] = cellOf(bl[a], a);
      triCellHi_[3 * t + a] = cellOf(bh[a], a);
    }
    for (int z = triCellLo_[3 * t + 2]; z <= triCellHi_[3 * t + 2]; ++z)
      for (int y = triCellLo_[3 * t + 1]; y <= triCellHi_[3 * t + 1]; ++y)
        for (int x = triCellLo_[3 * t]; x <= triCellHi_[3 * t]; ++x)
          ++cellStart_[(z * dims_[1] + y) * dims_[0] + x + 1];
  }
  for (int c = 0; c < nCells; ++c) cellStart_[c + 1] += cellStart_[c];
  cellEntries_.resize(cellStart_[nCells]);
  // Fill with a running cursor per cell, triangles in increasing order.
  std::vector<int>& cursor = fillCursor_;
  cursor.assign(cellStart_.begin(), cellStart_.end() - 1);
  for (int t = 0; t < nTri; ++t) {
    const TriangleFrame& tf = triFrame_[t];
    CellEntry e;
    for (int a = 0; a < 3; ++a) {
      e.lo[a] = std::min(tf.lo0[a], tf.lo1[a]);
      e.hi[a] = std::max(tf.hi0[a], tf.hi1[a]);
    }
    e.tri = t;
    for (int z = triCellLo_[3 * t + 2]; z <= triCellHi_[3 * t + 2]; ++z)
      for (int y = triCellLo_[3 * t + 1]; y <= triCellHi_[3 * t + 1]; ++y)
        for (int x = triCellLo_[3 * t]; x <= triCellHi_[3 * t]; ++x)
          cellEntries_[cursor[(z * dims_[1] + y) * dims_[0] + x]++] = e;
  }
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
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    const float l = (pm[a] - reach - gridMin_[a]) * invCell_;
    const float h = (pm[a] + reach - gridMin_[a]) * invCell_;
    if (h < 0.0f || l >= static_cast<float>(dims_[a])) return best;
    lo[a] = std::max(0, static_cast<int>(l));
    hi[a] = std::min(dims_[a] - 1, static_cast<int>(h));
  }
  for (int z = lo[2]; z <= hi[2]; ++z)
    for (int y = lo[1]; y <= hi[1]; ++y)
      for (int x = lo[0]; x <= hi[0]; ++x) {
        const int c = (z * dims_[1] + y) * dims_[0] + x;
        for (int i = cellStart_[c]; i < cellStart_[c + 1]; ++i) {
          const CellEntry& e = cellEntries_[i];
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
      }
  return best;
}

void BodyCollider::searchVertex(int v, const Vec3f& x, float alpha) {
  Vec3f b;
  const int t = search(x, alpha, b, tri_[v]);
  tri_[v] = t;
  if (t < 0) {
    offset_[v] = x - alpha * translation_;  // where it is in the translating frame
    return;
  }
  bary_[v] = b;
  const TriangleFrame& tf = triFrame_[t];
  corners_[v] = {tf.a0, tf.b0, tf.c0, tf.a1, tf.b1, tf.c1};
  const Vec3i& f = faces_[t];
  const Vec3f p = b[0] * bodyVertex(f[0], alpha) + b[1] * bodyVertex(f[1], alpha) +
                  b[2] * bodyVertex(f[2], alpha);
  offset_[v] = x - p;
}

void BodyCollider::beginFrame(ClothSolver& s) {
  const int n = s.vertexCount();
  tri_.resize(n, -1);  // last frame's triangles stay as search hints
  bary_.resize(n);
  offset_.resize(n);
  corners_.resize(n);
  researched_.assign(n, 0);
  buildGrid();
  const std::vector<Vec4f>& x = s.state().x;
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 256), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) searchVertex(v, toVec3(x[v]), 0.0f);
  });
}

void BodyCollider::afterStep(ClothSolver& s, int step) {
  const float alpha = s.bodyAlpha(step), beta = 1.0f - alpha;
  const float invFrame =
      1.0f / (static_cast<float>(s.params().stepsPerFrame) * s.params().dt);
  const float thick = params_.thickness, r2 = params_.searchRadius * params_.searchRadius;
  const float mu = params_.friction;
  std::vector<Vec4f>& X = s.state().x;
  std::vector<Vec4f>& V = s.state().v;
  const int n = s.vertexCount();
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 256), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      if (s.isPinned(v)) continue;
      Vec3f x = toVec3(X[v]);
      if (tri_[v] < 0) {
        if ((x - alpha * translation_ - offset_[v]).squaredNorm() <= r2) continue;
        searchVertex(v, x, alpha);
        ++researched_[v];
        if (tri_[v] < 0) continue;
      }
      // The cached contact at alpha (the same arithmetic as bodyVertex, from the copies).
      const ContactCorners* k = &corners_[v];
      Vec3f A = beta * k->a0 + alpha * k->a1, B = beta * k->b0 + alpha * k->b1,
            C = beta * k->c0 + alpha * k->c1;
      Vec3f p = bary_[v][0] * A + bary_[v][1] * B + bary_[v][2] * C;
      if ((x - p - offset_[v]).squaredNorm() > r2) {
        searchVertex(v, x, alpha);
        ++researched_[v];
        if (tri_[v] < 0) continue;
        k = &corners_[v];  // the new triangle's point and plane
        A = beta * k->a0 + alpha * k->a1, B = beta * k->b0 + alpha * k->b1,
        C = beta * k->c0 + alpha * k->c1;
        p = bary_[v][0] * A + bary_[v][1] * B + bary_[v][2] * C;
      }
      Vec3f nrm = (B - A).cross(C - A);
      const float len = nrm.norm();
      if (!(len > 0.0f)) continue;
      nrm /= len;
      const float d = (x - p).dot(nrm);
      if (d >= thick) continue;
      x += (thick - d) * nrm;
      X[v] = toVec4(x);
      const Vec3f& q = bary_[v];
      const Vec3f vBody =
          (q[0] * (k->a1 - k->a0) + q[1] * (k->b1 - k->b0) + q[2] * (k->c1 - k->c0)) * invFrame;
      const Vec3f vel = toVec3(V[v]);
      const Vec3f u = vel - vBody;
      const float un = u.dot(nrm);
      if (un >= 0.0f) continue;
      Vec3f ut = u - un * nrm;
      const float utLen = ut.norm();
      if (utLen > 0.0f) ut *= std::max(0.0f, 1.0f - mu * (-un) / utLen);
      V[v] = toVec4(vBody + ut);
    }
  }, tbb::static_partitioner());
}

long BodyCollider::researchesLastFrame() const {
  long sum = 0;
  for (int r : researched_) sum += r;
  return sum;
}

}  // namespace simulcap
