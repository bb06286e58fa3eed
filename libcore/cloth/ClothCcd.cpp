#include "cloth/ClothCcd.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "cloth/BodyCollision.h"
#include "cloth/ClothSolver.h"

namespace simulcap {
namespace {

using Vec3d = Eigen::Vector3d;

double cubicAt(const double c[4], double t) { return ((c[3] * t + c[2]) * t + c[1]) * t + c[0]; }

/// Bisection on [lo, hi] where the cubic is monotone and changes sign (or touches 0).
double bisect(const double c[4], double lo, double hi) {
  double flo = cubicAt(c, lo);
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double fm = cubicAt(c, mid);
    if ((fm <= 0.0) == (flo <= 0.0) && fm != 0.0) {
      lo = mid, flo = fm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

/// The coplanarity cubic ((e1 x e2) . e3) with e_k(t) = E_k + t D_k.
void coplanarityCubic(const Vec3d& A, const Vec3d& dA, const Vec3d& B, const Vec3d& dB,
                      const Vec3d& C, const Vec3d& dC, double c[4]) {
  const Vec3d AB = A.cross(B), dAB = dA.cross(B) + A.cross(dB), dAdB = dA.cross(dB);
  c[0] = AB.dot(C);
  c[1] = dAB.dot(C) + AB.dot(dC);
  c[2] = dAdB.dot(C) + dAB.dot(dC);
  c[3] = dAdB.dot(dC);
}

Vec3f lerp(const Vec3f& x0, const Vec3f& x1, double t) {
  return (x0.cast<double>() + t * (x1 - x0).cast<double>()).cast<float>();
}

}  // namespace

int cubicRootsInUnitInterval(double c0, double c1, double c2, double c3, double roots[3]) {
  const double c[4] = {c0, c1, c2, c3};
  // Split [0, 1] at the critical points (roots of c1 + 2 c2 t + 3 c3 t^2).
  double cuts[4] = {0.0, 0.0, 0.0, 0.0};
  int nCuts = 0;
  cuts[nCuts++] = 0.0;
  const double qa = 3.0 * c3, qb = 2.0 * c2, qc = c1;
  double crit[2];
  int nCrit = 0;
  if (qa != 0.0) {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      // Numerically stable quadratic roots.
      const double q = -0.5 * (qb + (qb >= 0.0 ? sq : -sq));
      if (q != 0.0) crit[nCrit++] = q / qa, crit[nCrit++] = qc / q;
      else crit[nCrit++] = 0.0;
    }
  } else if (qb != 0.0) {
    crit[nCrit++] = -qc / qb;
  }
  std::sort(crit, crit + nCrit);
  for (int i = 0; i < nCrit; ++i) {
    if (crit[i] > 0.0 && crit[i] < 1.0) cuts[nCuts++] = crit[i];
  }
  cuts[nCuts++] = 1.0;
  if (c0 == 0.0 && c1 == 0.0 && c2 == 0.0 && c3 == 0.0) return roots[0] = 0.0, 1;
  int n = 0;
  for (int i = 0; i + 1 < nCuts && n < 3; ++i) {
    const double lo = cuts[i], hi = cuts[i + 1];
    const double flo = cubicAt(c, lo), fhi = cubicAt(c, hi);
    double r;
    if (flo == 0.0) {
      r = lo;
    } else if ((flo < 0.0) != (fhi < 0.0) || fhi == 0.0) {
      r = fhi == 0.0 ? hi : bisect(c, lo, hi);
    } else {
      continue;
    }
    if (n > 0 && r <= roots[n - 1]) continue;  // a root on a cut, counted once
    roots[n++] = r;
  }
  return n;
}

float segmentSegmentClosest(const Vec3f& p, const Vec3f& q, const Vec3f& r, const Vec3f& s,
                            float& a, float& b) {
  const Vec3f d1 = q - p, d2 = s - r, rr = p - r;
  const float aa = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(rr);
  const float tiny = 1e-20f;
  if (aa <= tiny && e <= tiny) {
    a = b = 0.0f;
  } else if (aa <= tiny) {
    a = 0.0f;
    b = std::clamp(f / e, 0.0f, 1.0f);
  } else {
    const float c = d1.dot(rr);
    if (e <= tiny) {
      b = 0.0f;
      a = std::clamp(-c / aa, 0.0f, 1.0f);
    } else {
      const float bb = d1.dot(d2), denom = aa * e - bb * bb;
      a = denom > 0.0f ? std::clamp((bb * f - c * e) / denom, 0.0f, 1.0f) : 0.0f;
      b = (bb * a + f) / e;
      if (b < 0.0f) {
        b = 0.0f;
        a = std::clamp(-c / aa, 0.0f, 1.0f);
      } else if (b > 1.0f) {
        b = 1.0f;
        a = std::clamp((bb - c) / aa, 0.0f, 1.0f);
      }
    }
  }
  return ((p + a * d1) - (r + b * d2)).squaredNorm();
}

namespace {

/// @brief Times t in [0, 1] at which the three edge vectors A, B, C (linear in t from their
/// values at the start, 0, and end, 1, of the step) are coplanar: (A x B) . C = 0.
int coplanarTimes(const Vec3f& a0, const Vec3f& b0, const Vec3f& c0, const Vec3f& a1,
                  const Vec3f& b1, const Vec3f& c1, double roots[3]) {
  const Vec3d A = a0.cast<double>(), B = b0.cast<double>(), C = c0.cast<double>();
  const Vec3d dA = (a1 - a0).cast<double>(), dB = (b1 - b0).cast<double>(),
              dC = (c1 - c0).cast<double>();
  double c[4];
  coplanarityCubic(A, dA, B, dB, C, dC, c);
  return cubicRootsInUnitInterval(c[0], c[1], c[2], c[3], roots);
}

}  // namespace

bool vertexTriangleImpact(const Vec3f& p0, const Vec3f& a0, const Vec3f& b0, const Vec3f& c0,
                          const Vec3f& p1, const Vec3f& a1, const Vec3f& b1, const Vec3f& c1,
                          float eta, CcdHit& hit) {
  double roots[3];
  const int n = coplanarTimes(b0 - a0, c0 - a0, p0 - a0, b1 - a1, c1 - a1, p1 - a1, roots);
  for (int i = 0; i < n; ++i) {
    const double t = roots[i];
    const Vec3f p = lerp(p0, p1, t), a = lerp(a0, a1, t), b = lerp(b0, b1, t),
                cc = lerp(c0, c1, t);
    Vec3f w;
    const Vec3f q = closestPointOnTriangle(p, a, b, cc, w);
    if ((q - p).squaredNorm() <= eta * eta) {
      hit.t = t;
      hit.weights = w;
      hit.normal = (b - a).cross(cc - a).normalized();
      return true;
    }
  }
  return false;
}

bool edgeEdgeImpact(const Vec3f& x00, const Vec3f& x10, const Vec3f& x20, const Vec3f& x30,
                    const Vec3f& x01, const Vec3f& x11, const Vec3f& x21, const Vec3f& x31,
                    float eta, CcdHit& hit) {
  double roots[3];
  const int n =
      coplanarTimes(x10 - x00, x30 - x20, x20 - x00, x11 - x01, x31 - x21, x21 - x01, roots);
  for (int i = 0; i < n; ++i) {
    const double t = roots[i];
    const Vec3f p = lerp(x00, x01, t), q = lerp(x10, x11, t), r = lerp(x20, x21, t),
                s = lerp(x30, x31, t);
    float a, b;
    if (segmentSegmentClosest(p, q, r, s, a, b) <= eta * eta) {
      hit.t = t;
      hit.weights = Vec3f(a, b, 0.0f);
      const Vec3f d = (r + b * (s - r)) - (p + a * (q - p));
      const Vec3f crossN = (q - p).cross(s - r);
      hit.normal = d.squaredNorm() > 1e-24f ? d.normalized() : crossN.normalized();
      return true;
    }
  }
  return false;
}

// ---------------------------------------------------------------------------------------
// ClothSelfCollider

ClothSelfCollider::ClothSelfCollider(const ClothSolver& s, ClothCcdParams params)
    : params_(params), faces_(s.model().faces()) {
  std::vector<std::pair<int, int>> e;
  e.reserve(faces_.size() * 3);
  for (const Vec3i& f : faces_) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      e.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  edges_.reserve(2 * e.size());
  for (const auto& p : e) edges_.push_back(p.first), edges_.push_back(p.second);
  const int n = s.vertexCount();
  invMass_.resize(n);
  x0_.resize(n);
  x1_.resize(n);
  triCell_.resize(6 * faces_.size());
  triLo_.resize(faces_.size());
  triHi_.resize(faces_.size());
}

void ClothSelfCollider::buildGrid(const std::vector<Vec3f>& x0, const std::vector<Vec3f>& x1) {
  const float eta = params_.eta;
  Vec3f lo = Vec3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  double edgeSum = 0.0;
  for (std::size_t i = 0; i < x0.size(); ++i) {
    lo = lo.cwiseMin(x0[i]).cwiseMin(x1[i]);
    hi = hi.cwiseMax(x0[i]).cwiseMax(x1[i]);
  }
  for (std::size_t e = 0; e < edges_.size(); e += 2) {
    edgeSum += (x1[edges_[e]] - x1[edges_[e + 1]]).norm();
  }
  float cell = edges_.empty() ? 1.0f : static_cast<float>(edgeSum / (edges_.size() / 2));
  cell = std::max(cell, 1e-4f);
  lo -= Vec3f::Constant(eta);
  hi += Vec3f::Constant(eta);
  for (;;) {
    double cells = 1.0;
    for (int a = 0; a < 3; ++a) {
      dims_[a] = std::max(1, static_cast<int>(std::ceil((hi[a] - lo[a]) / cell)) + 1);
      cells *= dims_[a];
    }
    if (cells <= 1.0e6) break;
    cell *= 1.5f;
  }
  invCell_ = 1.0f / cell;
  gridMin_ = lo;
  const int nCells = dims_[0] * dims_[1] * dims_[2];
  cellStart_.assign(nCells + 1, 0);
  auto cellOf = [&](float x, int a) {
    return std::clamp(static_cast<int>((x - gridMin_[a]) * invCell_), 0, dims_[a] - 1);
  };
  const int nTri = static_cast<int>(faces_.size());
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      for (int c = 0; c < nCells; ++c) cellStart_[c + 1] += cellStart_[c];
      cellTris_.resize(cellStart_[nCells]);
      cursor_.assign(cellStart_.begin(), cellStart_.end() - 1);
    }
    for (int t = 0; t < nTri; ++t) {
      int* tc = &triCell_[6 * t];
      if (pass == 0) {
        Vec3f bl = x0[faces_[t][0]], bh = bl;
        for (int k = 0; k < 3; ++k) {
          bl = bl.cwiseMin(x0[faces_[t][k]]).cwiseMin(x1[faces_[t][k]]);
          bh = bh.cwiseMax(x0[faces_[t][k]]).cwiseMax(x1[faces_[t][k]]);
        }
        triLo_[t] = bl - Vec3f::Constant(eta), triHi_[t] = bh + Vec3f::Constant(eta);
        for (int a = 0; a < 3; ++a) tc[a] = cellOf(triLo_[t][a], a), tc[3 + a] = cellOf(triHi_[t][a], a);
      }
      for (int z = tc[2]; z <= tc[5]; ++z)
        for (int y = tc[1]; y <= tc[4]; ++y)
          for (int x = tc[0]; x <= tc[3]; ++x) {
            const int c = (z * dims_[1] + y) * dims_[0] + x;
            if (pass == 0) ++cellStart_[c + 1];
            else cellTris_[cursor_[c]++] = t;
          }
    }
  }
}

bool ClothSelfCollider::applyCorrection(ClothSolver& s, const int* idx, const float* c, int n,
                                        const Vec3f& normal) {
  float d0 = 0.0f, d1 = 0.0f, wsum = 0.0f;
  for (int k = 0; k < n; ++k) {
    d0 += c[k] * x0_[idx[k]].dot(normal);
    d1 += c[k] * x1_[idx[k]].dot(normal);
    wsum += c[k] * c[k] * invMass_[idx[k]];
  }
  if (!(wsum > 0.0f)) return false;
  const float side = d0 >= 0.0f ? 1.0f : -1.0f;
  const float target = side * params_.eta;
  if (side * d1 >= params_.eta) return false;  // already separated on its own side
  const float lambda = (target - d1) / wsum;
  std::vector<Vec4f>& V = s.state().v;
  float vn = 0.0f;
  for (int k = 0; k < n; ++k) {
    x1_[idx[k]] += (c[k] * invMass_[idx[k]] * lambda) * normal;
    vn += c[k] * toVec3(V[idx[k]]).dot(normal);
  }
  if (side * vn < 0.0f) {  // approaching: inelastic impulse, relative normal velocity 0
    const float mu = vn / wsum;
    for (int k = 0; k < n; ++k) V[idx[k]] -= toVec4((c[k] * invMass_[idx[k]] * mu) * normal);
  }
  ++hits_;
  return true;
}

void ClothSelfCollider::afterStep(ClothSolver& s, int) {
  const int n = s.vertexCount();
  const std::vector<Vec4f>& xPrev = s.previousPositions();
  std::vector<Vec4f>& X = s.state().x;
  const std::vector<float>& m = s.model().masses();
  for (int i = 0; i < n; ++i) {
    x0_[i] = toVec3(xPrev[i]);
    x1_[i] = toVec3(X[i]);
    invMass_[i] = s.isPinned(i) ? 0.0f : 1.0f / m[i];
  }
  const float eta = params_.eta;
  auto cellRange = [&](const Vec3f& a, const Vec3f& b, const Vec3f& c, const Vec3f& d, int lo[3],
                       int hi[3]) {
    const Vec3f bl = a.cwiseMin(b).cwiseMin(c).cwiseMin(d), bh = a.cwiseMax(b).cwiseMax(c).cwiseMax(d);
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::clamp(static_cast<int>((bl[k] - eta - gridMin_[k]) * invCell_), 0, dims_[k] - 1);
      hi[k] = std::clamp(static_cast<int>((bh[k] + eta - gridMin_[k]) * invCell_), 0, dims_[k] - 1);
    }
  };
  bool any = true;
  for (int pass = 0; pass < params_.maxPasses && any; ++pass) {
    any = false;
    buildGrid(x0_, x1_);
    int lo[3], hi[3];
    // Vertex-triangle.
    for (int v = 0; v < n; ++v) {
      cellRange(x0_[v], x1_[v], x0_[v], x1_[v], lo, hi);
      const Vec3f vLo = x0_[v].cwiseMin(x1_[v]), vHi = x0_[v].cwiseMax(x1_[v]);
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x) {
            const int c = (z * dims_[1] + y) * dims_[0] + x;
            for (int i = cellStart_[c]; i < cellStart_[c + 1]; ++i) {
              const int t = cellTris_[i];
              // Swept boxes (the triangle's inflated by eta) must overlap.
              if ((vHi.array() < triLo_[t].array()).any() ||
                  (vLo.array() > triHi_[t].array()).any()) {
                continue;
              }
              const Vec3i& f = faces_[t];
              if (f[0] == v || f[1] == v || f[2] == v) continue;
              CcdHit h;
              if (!vertexTriangleImpact(x0_[v], x0_[f[0]], x0_[f[1]], x0_[f[2]], x1_[v],
                                        x1_[f[0]], x1_[f[1]], x1_[f[2]], eta, h)) {
                continue;
              }
              const int idx[4] = {v, f[0], f[1], f[2]};
              const float cw[4] = {1.0f, -h.weights[0], -h.weights[1], -h.weights[2]};
              any = applyCorrection(s, idx, cw, 4, h.normal) || any;
            }
          }
    }
    // Edge-edge: each edge against the edges of the triangles in its cells.
    for (std::size_t e = 0; e < edges_.size(); e += 2) {
      const int p = edges_[e], q = edges_[e + 1];
      cellRange(x0_[p], x1_[p], x0_[q], x1_[q], lo, hi);
      const Vec3f eLo = x0_[p].cwiseMin(x1_[p]).cwiseMin(x0_[q]).cwiseMin(x1_[q]);
      const Vec3f eHi = x0_[p].cwiseMax(x1_[p]).cwiseMax(x0_[q]).cwiseMax(x1_[q]);
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x) {
            const int c = (z * dims_[1] + y) * dims_[0] + x;
            for (int i = cellStart_[c]; i < cellStart_[c + 1]; ++i) {
              const int t = cellTris_[i];
              if ((eHi.array() < triLo_[t].array()).any() ||
                  (eLo.array() > triHi_[t].array()).any()) {
                continue;
              }
              const Vec3i& f = faces_[t];
              for (int k = 0; k < 3; ++k) {
                const int r = std::min(f[k], f[(k + 1) % 3]), u = std::max(f[k], f[(k + 1) % 3]);
                if (!(p < r || (p == r && q < u))) continue;  // each pair once per cell
                if (r == p || r == q || u == p || u == q) continue;
                // The other edge's own swept box, inflated by eta.
                const Vec3f oLo = x0_[r].cwiseMin(x1_[r]).cwiseMin(x0_[u]).cwiseMin(x1_[u]);
                const Vec3f oHi = x0_[r].cwiseMax(x1_[r]).cwiseMax(x0_[u]).cwiseMax(x1_[u]);
                if ((eHi.array() + eta < oLo.array()).any() ||
                    (eLo.array() - eta > oHi.array()).any()) {
                  continue;
                }
                CcdHit h;
                if (!edgeEdgeImpact(x0_[p], x0_[q], x0_[r], x0_[u], x1_[p], x1_[q], x1_[r],
                                    x1_[u], eta, h)) {
                  continue;
                }
                const float a = h.weights[0], b = h.weights[1];
                const int idx[4] = {p, q, r, u};
                // normal points from edge (p, q) to edge (r, u): c for (r, u) positive.
                const float cw[4] = {-(1.0f - a), -a, 1.0f - b, b};
                any = applyCorrection(s, idx, cw, 4, h.normal) || any;
              }
            }
          }
    }
  }
  if (any) ++unresolved_;
  for (int i = 0; i < n; ++i) X[i] = toVec4(x1_[i]);
}

}  // namespace simulcap
