#include "cloth/ClothCcd.h"

#include "base/Error.h"
#include "config/Config.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cloth/BodyCollision.h"
#include "cloth/ClothSolver.h"

namespace simulcap {

ClothCcdParams ClothCcdParams::fromConfig(const Config& c) {
  ClothCcdParams p;
  p.eta = c.get<float>("cloth.ccd.eta_m");
  p.hysteresis = c.get<float>("cloth.ccd.hysteresis");
  p.maxPasses = c.get<int>("cloth.ccd.max_passes");
  p.reach = c.get<float>("cloth.ccd.reach_m");
  p.maxReach = c.get<float>("cloth.ccd.max_reach_m");
  p.localBudget = c.get<float>("cloth.ccd.local_budget_m");
  p.framesPerSearch = c.get<int>("cloth.ccd.frames_per_search");
  p.selfCollision = c.get<bool>("cloth.ccd.self_collision");
  p.selfRings = c.get<int>("cloth.ccd.self_rings");
  p.layerOrder = c.get<bool>("cloth.ccd.layer_order");
  p.layerOrderMinCos = c.get<float>("cloth.ccd.layer_order_min_cos");
  p.lowerLayerWeight = c.get<float>("cloth.ccd.lower_layer_weight");
  auto bad = [](const char* key, const std::string& what) {
    throw UsageError(std::string("config: cloth.ccd.") + key + " must be " + what);
  };
  if (!(p.eta > 0.0f)) bad("eta_m", "> 0");
  if (!(p.hysteresis >= 1.0f)) bad("hysteresis", ">= 1");
  if (p.maxPasses < 1) bad("max_passes", ">= 1");
  if (!(p.reach > 0.0f)) bad("reach_m", "> 0");
  if (!(p.maxReach >= p.reach)) bad("max_reach_m", ">= reach_m");
  if (!(p.localBudget >= 0.0f)) bad("local_budget_m", ">= 0");
  if (p.framesPerSearch < 1) bad("frames_per_search", ">= 1");
  if (p.selfRings < 1) bad("self_rings", ">= 1");
  if (!(p.layerOrderMinCos >= -1.0f && p.layerOrderMinCos <= 1.0f)) bad("layer_order_min_cos", "in [-1, 1]");
  if (!(p.lowerLayerWeight >= 0.0f && p.lowerLayerWeight <= 1.0f)) bad("lower_layer_weight", "in [0, 1]");
  return p;
}
namespace {

using Vec3d = Eigen::Vector3d;

double cubicAt(const double c[4], double t) { return ((c[3] * t + c[2]) * t + c[1]) * t + c[0]; }

/// Bisection on [lo, hi] where the cubic is monotone and changes sign (or touches 0).
double bisect(const double c[4], double lo, double hi) {
  // Safeguarded Newton (the cubic is monotone on [lo, hi] and changes sign there): a Newton
  // step from the better end when it stays inside the bracket, else bisection; the bracket
  // shrinks every iteration. Stops at a bracket of 1e-15 (or an exact zero).
  double flo = cubicAt(c, lo);
  double t = 0.5 * (lo + hi);
  for (int i = 0; i < 60 && hi - lo > 1e-15; ++i) {
    const double ft = cubicAt(c, t);
    if (ft == 0.0) return t;
    if ((ft < 0.0) == (flo < 0.0)) {
      lo = t, flo = ft;
    } else {
      hi = t;
    }
    const double d = (3.0 * c[3] * t + 2.0 * c[2]) * t + c[1];
    const double tn = d != 0.0 ? t - ft / d : lo;
    t = (tn > lo && tn < hi) ? tn : 0.5 * (lo + hi);
  }
  return t;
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
// ClothLayerCollider

namespace {

/// Contact normals whose direction is this close to tangential (|n . N| below it, N the
/// mean surface normal of the two primitives) are not oriented by the layer order.
constexpr float kMinLayerAlignment = 0.3f;
/// Layers beyond this count skip the distance transform (every vertex counts as near).
constexpr int kMaxTransformLayers = 8;
/// A reach that cannot matter (no pair is possible).
constexpr float kHugeReach = 1.0e9f;
/// Distance transform: at most this many cells (coarser cells beyond).
constexpr double kMaxTransformCells = 1.0e6;
/// Distance transform: distances up to this (m) are resolved; farther counts as this far.
constexpr float kTransformRange = 0.4f;
/// A pair re-based to less than this slack (m) over eta is resting: it is not re-based
/// again for kRestingHold steps (its tests still run every step).
constexpr float kRestingSlack = 0.0005f;
constexpr int kRestingHold = 8;
/// holdUntil of a pair that a local search removes.
constexpr int kDeadPair = std::numeric_limits<int>::min();
/// Pairs per chunk of the parallel filter pass.
constexpr int kFilterChunk = 1024;

inline float boxDist2(const Vec4f& lo1, const Vec4f& hi1, const Vec4f& lo2, const Vec4f& hi2) {
  const Vec4f gap = (lo2 - hi1).cwiseMax(lo1 - hi2).cwiseMax(Vec4f::Zero());
  return gap.squaredNorm();
}

inline bool sweptBoxesApart(const Vec4f& lo1, const Vec4f& hi1, const Vec4f& lo2,
                            const Vec4f& hi2, float eta) {
  const Vec4f e = Vec4f::Constant(eta);
  return ((lo1 - hi2).array() > e.array()).any() || ((lo2 - hi1).array() > e.array()).any();
}

/// Cross product of the xyz parts (w = 0 in and out); Eigen's vectorised cross3 (building
/// the result from scalars made the compiler go through the stack, with store-forwarding
/// stalls that cost more than the arithmetic).
inline Vec4f cross3(const Vec4f& a, const Vec4f& b) { return a.cross3(b); }

/// Whether f(t) = (A(t) x B(t)) . C(t), with A, B, C linear from A0 (t = 0) to A1 (t = 1),
/// certainly has no root in [0, 1]: its cubic Bernstein coefficients
///   k0 = [A0 B0 C0], k1 = [A1 B0 C0] + [A0 B1 C0] + [A0 B0 C1] (times 1/3),
///   k2 = [A1 B1 C0] + [A1 B0 C1] + [A0 B1 C1] (times 1/3), k3 = [A1 B1 C1]
/// share a strict sign, with a margin far above the float rounding of the products (a
/// conservative prefilter of the coplanarity cubic; Tang et al. 2010's non-penetration
/// filters, here in Bernstein form). Also gives k3 and |A1 x B1|: |k3| / |A1 x B1| is the
/// distance at t = 1 of C's tip from the plane of A and B (vertex-triangle) or between the
/// two lines (edge-edge), a lower bound of the primitives' distance.
inline bool noCoplanarity(const Vec4f& A0, const Vec4f& B0, const Vec4f& C0, const Vec4f& A1,
                          const Vec4f& B1, const Vec4f& C1, float& k3, float& n11) {
  const Vec4f x00 = cross3(A0, B0), x11 = cross3(A1, B1);
  const Vec4f xm = cross3(A1, B0) + cross3(A0, B1);
  const float k0 = x00.dot(C0);
  k3 = x11.dot(C1);
  n11 = x11.norm();
  if ((k0 > 0.0f) != (k3 > 0.0f)) return false;
  const float k1 = xm.dot(C0) + x00.dot(C1);
  const float k2 = x11.dot(C0) + xm.dot(C1);
  // L1 norms bound the lengths from above: a larger, still tiny, margin.
  const float tol = 1e-5f * (A0.cwiseAbs().sum() + A1.cwiseAbs().sum()) *
                    (B0.cwiseAbs().sum() + B1.cwiseAbs().sum()) *
                    (C0.cwiseAbs().sum() + C1.cwiseAbs().sum());
  if (k0 > 0.0f) return k0 > tol && k1 > tol && k2 > tol && k3 > tol;
  return k0 < -tol && k1 < -tol && k2 < -tol && k3 < -tol;
}

/// Bits of cells of a 3D grid, rows along x of @p words 64-bit words.
struct BitGrid {
  int nx = 1, ny = 1, nz = 1, words = 1;
  std::size_t size() const { return static_cast<std::size_t>(ny) * nz * words; }
  std::size_t row(int y, int z) const { return (static_cast<std::size_t>(z) * ny + y) * words; }
};

}  // namespace

std::vector<int> ClothLayerCollider::componentLayers(const ClothModel& model) {
  const int n = model.vertexCount();
  std::vector<int> parent(n);
  for (int i = 0; i < n; ++i) parent[i] = i;
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (const Vec3i& f : model.faces()) {
    for (int k = 1; k < 3; ++k) {
      const int a = find(f[0]), b = find(f[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<int> label(n, -1), layer(n);
  int next = 0;
  for (int i = 0; i < n; ++i) {
    const int r = find(i);
    if (label[r] < 0) label[r] = next++;
    layer[i] = label[r];
  }
  return layer;
}

ClothLayerCollider::ClothLayerCollider(const ClothSolver& s, ClothCcdParams params)
    : ClothLayerCollider(s, componentLayers(s.model()), params) {}

ClothLayerCollider::ClothLayerCollider(const ClothSolver& s, std::vector<int> layerOfVertex,
                                       ClothCcdParams params)
    : params_(params), layer_(std::move(layerOfVertex)), faces_(s.model().faces()) {
  const int n = s.vertexCount();
  if (static_cast<int>(layer_.size()) != n) {
    throw std::invalid_argument("ClothLayerCollider: " + std::to_string(layer_.size()) +
                                " layer ids for " + std::to_string(n) + " vertices");
  }
  if (!(params_.eta > 0.0f) || !(params_.reach > 0.0f) || !(params_.maxReach >= params_.reach) ||
      !(params_.localBudget >= 0.0f) || params_.maxPasses < 1 || params_.framesPerSearch < 1 ||
      !(params_.lowerLayerWeight >= 0.0f && params_.lowerLayerWeight <= 1.0f) ||
      params_.selfRings < 1 || !(params_.hysteresis >= 1.0f)) {
    throw std::invalid_argument(
        "ClothLayerCollider: eta, reach > 0, maxReach >= reach, localBudget >= 0, "
        "maxPasses, framesPerSearch, selfRings >= 1, hysteresis >= 1, lowerLayerWeight in "
        "[0, 1]");
  }
  for (int v = 0; v < n; ++v) {
    if (layer_[v] < 0) throw std::invalid_argument("ClothLayerCollider: negative layer id");
    layerCount_ = std::max(layerCount_, layer_[v] + 1);
  }
  for (std::size_t t = 0; t < faces_.size(); ++t) {
    const Vec3i& f = faces_[t];
    if (layer_[f[0]] != layer_[f[1]] || layer_[f[0]] != layer_[f[2]]) {
      throw std::invalid_argument("ClothLayerCollider: face " + std::to_string(t) +
                                  " has vertices in different layers");
    }
  }
  // Edges (unique, sorted by (min, max)) and their faces.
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
  const int nE = static_cast<int>(e.size()), nT = static_cast<int>(faces_.size());
  edges_.reserve(2 * e.size());
  for (const auto& p : e) edges_.push_back(p.first), edges_.push_back(p.second);
  edgeFaces_.assign(2 * nE, -1);
  for (int t = 0; t < nT; ++t) {
    const Vec3i& f = faces_[t];
    for (int k = 0; k < 3; ++k) {
      const std::pair<int, int> key(std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3]));
      const int id = static_cast<int>(std::lower_bound(e.begin(), e.end(), key) - e.begin());
      int* slot = &edgeFaces_[2 * id];
      if (slot[0] < 0) slot[0] = t;
      else if (slot[1] < 0) slot[1] = t;
    }
  }
  // CSR vertex -> faces and vertex -> edges.
  vertFaceStart_.assign(n + 1, 0);
  for (const Vec3i& f : faces_) {
    for (int k = 0; k < 3; ++k) ++vertFaceStart_[f[k] + 1];
  }
  for (int v = 0; v < n; ++v) vertFaceStart_[v + 1] += vertFaceStart_[v];
  vertFaces_.resize(vertFaceStart_[n]);
  std::vector<int> cur(vertFaceStart_.begin(), vertFaceStart_.end() - 1);
  for (int t = 0; t < nT; ++t) {
    for (int k = 0; k < 3; ++k) vertFaces_[cur[faces_[t][k]]++] = t;
  }
  vertEdgeStart_.assign(n + 1, 0);
  for (int i = 0; i < 2 * nE; ++i) ++vertEdgeStart_[edges_[i] + 1];
  for (int v = 0; v < n; ++v) vertEdgeStart_[v + 1] += vertEdgeStart_[v];
  vertEdges_.resize(vertEdgeStart_[n]);
  cur.assign(vertEdgeStart_.begin(), vertEdgeStart_.end() - 1);
  for (int i = 0; i < nE; ++i) {
    vertEdges_[cur[edges_[2 * i]]++] = i;
    vertEdges_[cur[edges_[2 * i + 1]]++] = i;
  }
  // Self-collision: every vertex's topological neighbourhood, the vertices 1 ..
  // selfRings - 1 edges away (breadth-first over the edges), sorted, as CSR.
  ringStart_.assign(n + 1, 0);
  ring_.clear();
  if (params_.selfCollision && params_.selfRings > 1) {
    std::vector<int> depth(n, -1), frontier, next, found;
    for (int v = 0; v < n; ++v) {
      found.clear();
      frontier.assign(1, v);
      depth[v] = 0;
      for (int d = 1; d < params_.selfRings && !frontier.empty(); ++d) {
        next.clear();
        for (int a : frontier) {
          for (int i = vertEdgeStart_[a]; i < vertEdgeStart_[a + 1]; ++i) {
            const int e = vertEdges_[i];
            const int b = edges_[2 * e] == a ? edges_[2 * e + 1] : edges_[2 * e];
            if (depth[b] >= 0) continue;
            depth[b] = d;
            next.push_back(b);
            found.push_back(b);
          }
        }
        frontier.swap(next);
      }
      depth[v] = -1;
      for (int b : found) depth[b] = -1;
      std::sort(found.begin(), found.end());
      ring_.insert(ring_.end(), found.begin(), found.end());
      ringStart_[v + 1] = static_cast<int>(ring_.size());
    }
  }
  topoMark_.assign(n, 0);
  borderVertex_.assign(n, 0);
  for (int i = 0; i < nE; ++i) {
    if (edgeFaces_[2 * i + 1] < 0) borderVertex_[edges_[2 * i]] = borderVertex_[edges_[2 * i + 1]] = 1;
  }
  invMass_.resize(n);
  refreshMasses(s);
  ref_.assign(n, Vec4f::Zero());
  rmot_.assign(n, params_.reach);
  reach_.assign(n, 0.0f);
  reach2_.assign(n, -1.0f);  // no search yet: the first check fails and searches
  dlb_.assign(n, 0.0f);
  grown_.assign(n, 0);
  violated_.assign(n, 0);
  vertActive_.assign(n, 0);
  meanWeight_.assign(n, 1.0f);
  pathLength_.assign(n, 0.0f);
  touched_.assign(n, -1);
  triReach_.resize(nT);
  triActive_.resize(nT);
  triGrown_.resize(nT);
  triLo_.resize(nT);
  triHi_.resize(nT);
  edgeReach_.resize(nE);
  edgeActive_.resize(nE);
  edgeGrown_.resize(nE);
  edgeLo_.resize(nE);
  edgeHi_.resize(nE);
  stamp_.assign(nT + nE, 0);
  vertStamp_.assign(n, 0);
  searchRef_.assign(n, Vec4f::Zero());
  pathRef_.assign(n, 0.0f);
  movedMark_.assign(n, 0);
  triMoved_.assign(nT, 0);
  edgeMoved_.assign(nE, 0);
  gridLayers_ = (layerCount_ >= 1 && layerCount_ <= kMaxTransformLayers) ? layerCount_ : 1;
}

void ClothLayerCollider::markNear(int a, int b) {
  if (++topoSerial_ == std::numeric_limits<int>::max()) {  // the marks start over
    std::fill(topoMark_.begin(), topoMark_.end(), 0);
    topoSerial_ = 1;
  }
  for (int v : {a, b}) {
    if (v < 0) continue;
    topoMark_[v] = topoSerial_;
    for (int i = ringStart_[v]; i < ringStart_[v + 1]; ++i) topoMark_[ring_[i]] = topoSerial_;
  }
}

bool ClothLayerCollider::topologicallyNear(int a, int b) const {
  if (a == b) return true;
  const int* lo = ring_.data() + ringStart_[a];
  const int* hi = ring_.data() + ringStart_[a + 1];
  return std::binary_search(lo, hi, b);
}

void ClothLayerCollider::countCandidates() {
  frame_.vtCandidates = static_cast<long>(vt_.size());
  frame_.eeCandidates = static_cast<long>(ee_.size());
  long self = 0;
  if (params_.selfCollision) {
    for (const VtPair& k : vt_) self += layer_[k.p] == layer_[k.a];
    for (const EePair& k : ee_) self += layer_[k.p] == layer_[k.r];
  }
  frame_.selfCandidates = self;
}

void ClothLayerCollider::rebuildPairLists() {
  // Vertex -> pair lists (the later passes test the pairs of the vertices just moved).
  const int n = static_cast<int>(ref_.size());
  auto csr = [&](std::vector<int>& start, std::vector<int>& list, const auto& pairs) {
    start.assign(n + 1, 0);
    for (const auto& k : pairs) {
      for (int j = 0; j < 4; ++j) ++start[k.vert(j) + 1];
    }
    for (int v = 0; v < n; ++v) start[v + 1] += start[v];
    list.resize(start[n]);
    cursor_.assign(start.begin(), start.end() - 1);
    for (int i = 0; i < static_cast<int>(pairs.size()); ++i) {
      for (int j = 0; j < 4; ++j) list[cursor_[pairs[i].vert(j)]++] = i;
    }
  };
  csr(vertVtStart_, vertVt_, vt_);
  csr(vertEeStart_, vertEe_, ee_);
  vtStamp_.assign(vt_.size(), -1);
  eeStamp_.assign(ee_.size(), -1);
}

bool ClothLayerCollider::localSearch(const std::vector<Vec4f>& X0, const std::vector<Vec4f>& X1) {
  const int n = static_cast<int>(ref_.size());
  const float eta = params_.eta, half = 0.5f * eta, budget = params_.localBudget;
  moved_.clear();
  bool regrid = false;
  for (int v = 0; v < n; ++v) {
    if (!violated_[v]) continue;
    // The new reference: the step's start (e = 0 there); it must stay within the budget
    // of the search's, the vertex must be near (in the grids), and this step's motion
    // within its reach (else a full search grows it).
    const Vec4f x = X0[v] - u0_;
    const float step = (X1[v] - x - u1_).norm();
    // A motion within this very step beyond the reach grows it, up to the largest motion
    // reach of the search (which the active sets assume).
    if (!vertActive_[v] || step > rmotMax_) return false;
    if ((x - searchRef_[v]).norm() > budget) {
      // Beyond the budget the grids no longer hold its primitives where the queries look.
      // Without distance bounds (every vertex near, its reach its motion reach: no reach
      // assumes the others' references stayed within the budget) the grids are simply
      // rebuilt at the current references; else a full search.
      if (distanceBoundsUsed_) return false;
      regrid = true;
    }
    moved_.push_back(v);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const Vec4f du = u1_ - u0_;
  for (int v : moved_) {
    ref_[v] = X0[v] - u0_;
    const float step = (X1[v] - ref_[v] - u1_).norm();
    if (step > reach_[v]) {
      const float grown = std::min(rmotMax_, step * 1.01f + 1e-6f);
      reachGrowth_ = std::max(reachGrowth_, grown - reach_[v]);
      reach_[v] = grown;
      reach2_[v] = grown * grown;
    }
    // Path length at the new reference (the step's start).
    pathRef_[v] = pathLength_[v] - (X1[v] - X0[v] - du).norm();
    violated_[v] = 0;
    movedMark_[v] = 1;
  }
  // The primitives that moved, their boxes; their old pairs die.
  movedTris_.clear();
  movedEdges_.clear();
  for (int v : moved_) {
    for (int i = vertFaceStart_[v]; i < vertFaceStart_[v + 1]; ++i) {
      const int t = vertFaces_[i];
      if (!triMoved_[t]) triMoved_[t] = 1, movedTris_.push_back(t);
    }
    for (int i = vertEdgeStart_[v]; i < vertEdgeStart_[v + 1]; ++i) {
      const int e = vertEdges_[i];
      if (!edgeMoved_[e]) edgeMoved_[e] = 1, movedEdges_.push_back(e);
    }
    for (int i = vertVtStart_[v]; i < vertVtStart_[v + 1]; ++i) vt_[vertVt_[i]].holdUntil = kDeadPair;
    for (int i = vertEeStart_[v]; i < vertEeStart_[v + 1]; ++i) ee_[vertEe_[i]].holdUntil = kDeadPair;
  }
  for (int t : movedTris_) {
    const Vec3i& f = faces_[t];
    triReach_[t] = std::max({reach_[f[0]], reach_[f[1]], reach_[f[2]]});
    triLo_[t] = ref_[f[0]].cwiseMin(ref_[f[1]]).cwiseMin(ref_[f[2]]);
    triHi_[t] = ref_[f[0]].cwiseMax(ref_[f[1]]).cwiseMax(ref_[f[2]]);
  }
  for (int e : movedEdges_) {
    edgeReach_[e] = std::max(reach_[edges_[2 * e]], reach_[edges_[2 * e + 1]]);
    edgeLo_[e] = ref_[edges_[2 * e]].cwiseMin(ref_[edges_[2 * e + 1]]);
    edgeHi_[e] = ref_[edges_[2 * e]].cwiseMax(ref_[edges_[2 * e + 1]]);
  }
  auto kept = [](const auto& k) { return k.holdUntil == kDeadPair; };
  vt_.erase(std::remove_if(vt_.begin(), vt_.end(), kept), vt_.end());
  ee_.erase(std::remove_if(ee_.begin(), ee_.end(), kept), ee_.end());
  if (regrid) {  // the grids at the current references and reaches: the budget starts anew
    buildGrids();
    std::copy(ref_.begin(), ref_.end(), searchRef_.begin());
    reachGrowth_ = 0.0f;
    ++frame_.regrids;
  }
  // New pairs in the reference configuration; the grids hold the search's boxes, which
  // the moved primitives left by at most the budget, inflated by the search's reaches,
  // which local growth exceeds by at most reachGrowth_: queries grow by both.
  const float extra = budget + reachGrowth_;
  const int nT = static_cast<int>(faces_.size());
  auto lbOf = [&](int a, int b, int c, int d, float* lb) {
    lb[0] = pathRef_[a], lb[1] = pathRef_[b], lb[2] = pathRef_[c], lb[3] = pathRef_[d];
  };
  auto addVtPair = [&](int p, int t) {
    const Vec3i& f = faces_[t];
    if (!pairAllowed(layer_[p], layer_[f[0]])) return;
    const float lim = eta + reach_[p] + triReach_[t];
    if (boxDist2(ref_[p], ref_[p], triLo_[t], triHi_[t]) > lim * lim) return;
    if (selfNearVt(p, f)) return;
    Vec3f w;
    const Vec3f xp = toVec3(ref_[p]);
    const Vec3f q = closestPointOnTriangle(xp, toVec3(ref_[f[0]]), toVec3(ref_[f[1]]),
                                           toVec3(ref_[f[2]]), w);
    const float d2 = (q - xp).squaredNorm();
    if (d2 > lim * lim) return;
    VtPair k{p, f[0], f[1], f[2], std::sqrt(d2), {}, t, 0};
    lbOf(p, f[0], f[1], f[2], k.lb);
    vt_.push_back(k);
  };
  auto addEePair = [&](int e1, int e2) {
    const int p = edges_[2 * e1], q = edges_[2 * e1 + 1], r = edges_[2 * e2], u = edges_[2 * e2 + 1];
    if (!pairAllowed(layer_[p], layer_[r])) return;
    const float lim = eta + edgeReach_[e1] + edgeReach_[e2];
    if (boxDist2(edgeLo_[e1], edgeHi_[e1], edgeLo_[e2], edgeHi_[e2]) > lim * lim) return;
    if (selfNearEe(p, q, r, u)) return;
    float a, b;
    const float d2 = segmentSegmentClosest(toVec3(ref_[p]), toVec3(ref_[q]), toVec3(ref_[r]),
                                           toVec3(ref_[u]), a, b);
    if (d2 > lim * lim) return;
    EePair k{p, q, r, u, std::sqrt(d2), {}, e1, e2, 0};
    lbOf(p, q, r, u, k.lb);
    ee_.push_back(k);
  };
  int c[6];
  auto visit = [&](const LayerGrid& g, int layer, const Vec4f& lo, const Vec4f& hi, float pad,
                   auto&& fn) {
    if (!cellRange(lo, hi, pad, c)) return;
    ++stampSerial_;
    for (int gl = 0; gl < gridLayers_; ++gl) {
      if (gridLayers_ > 1 && !pairAllowed(layer, gl)) continue;
      const int base = gl * cells_;
      for (int z = c[2]; z <= c[5]; ++z)
        for (int y = c[1]; y <= c[4]; ++y)
          for (int x = c[0]; x <= c[3]; ++x) {
            const int b = base + (z * dims_[1] + y) * dims_[0] + x;
            for (int i = g.start[b]; i < g.start[b + 1]; ++i) fn(g.items[i]);
          }
    }
  };
  for (int p : moved_) {  // moved vertex against all triangles
    visit(triGrid_, layer_[p], ref_[p], ref_[p], reach_[p] + half + extra, [&](int t) {
      if (stamp_[t] == stampSerial_) return;
      stamp_[t] = stampSerial_;
      addVtPair(p, t);
    });
  }
  for (int t : movedTris_) {  // moved triangle against the vertices that did not move
    if (!triActive_[t]) continue;
    visit(vertGrid_, layer_[faces_[t][0]], triLo_[t], triHi_[t], triReach_[t] + half + extra,
          [&](int p) {
            if (movedMark_[p] || vertStamp_[p] == stampSerial_) return;
            vertStamp_[p] = stampSerial_;
            addVtPair(p, t);
          });
  }
  for (int e1 : movedEdges_) {  // moved edge against all edges (moved pairs once)
    if (!edgeActive_[e1]) continue;
    visit(edgeGrid_, layer_[edges_[2 * e1]], edgeLo_[e1], edgeHi_[e1],
          edgeReach_[e1] + half + extra, [&](int e2) {
            if (e2 == e1 || stamp_[nT + e2] == stampSerial_) return;
            stamp_[nT + e2] = stampSerial_;
            if (edgeMoved_[e2] && e2 < e1) return;
            addEePair(e1, e2);
          });
  }
  for (int v : moved_) movedMark_[v] = 0;
  for (int t : movedTris_) triMoved_[t] = 0;
  for (int e : movedEdges_) edgeMoved_[e] = 0;
  rebuildPairLists();
  ++frame_.localSearches;
  frame_.localVertices += static_cast<long>(moved_.size());
  countCandidates();
  frame_.searchSeconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return true;
}

long ClothLayerCollider::verifyCache() const {
  const int n = static_cast<int>(ref_.size());
  const int nT = static_cast<int>(faces_.size()), nE = static_cast<int>(edges_.size() / 2);
  const float eta = params_.eta;
  std::vector<std::pair<int, int>> vt, ee;
  for (const VtPair& k : vt_) vt.emplace_back(k.p, k.tri);
  for (const EePair& k : ee_) ee.emplace_back(std::min(k.e1, k.e2), std::max(k.e1, k.e2));
  std::sort(vt.begin(), vt.end());
  std::sort(ee.begin(), ee.end());
  long missing = 0;
  for (int p = 0; p < n; ++p) {
    const Vec3f xp = toVec3(ref_[p]);
    for (int t = 0; t < nT; ++t) {
      const Vec3i& f = faces_[t];
      if (!pairAllowed(layer_[p], layer_[f[0]])) continue;
      if (selfNearVt(p, f)) continue;
      const float lim = eta + reach_[p] + std::max({reach_[f[0]], reach_[f[1]], reach_[f[2]]});
      Vec3f w;
      const Vec3f q = closestPointOnTriangle(xp, toVec3(ref_[f[0]]), toVec3(ref_[f[1]]),
                                             toVec3(ref_[f[2]]), w);
      if ((q - xp).squaredNorm() > lim * lim) continue;
      if (!std::binary_search(vt.begin(), vt.end(), std::make_pair(p, t))) ++missing;
    }
  }
  for (int e1 = 0; e1 < nE; ++e1) {
    const int p = edges_[2 * e1], q = edges_[2 * e1 + 1];
    for (int e2 = e1 + 1; e2 < nE; ++e2) {
      const int r = edges_[2 * e2], u = edges_[2 * e2 + 1];
      if (!pairAllowed(layer_[p], layer_[r])) continue;
      if (selfNearEe(p, q, r, u)) continue;
      const float lim = eta + std::max(reach_[p], reach_[q]) + std::max(reach_[r], reach_[u]);
      float a, b;
      if (segmentSegmentClosest(toVec3(ref_[p]), toVec3(ref_[q]), toVec3(ref_[r]),
                                toVec3(ref_[u]), a, b) > lim * lim) {
        continue;
      }
      if (!std::binary_search(ee.begin(), ee.end(), std::make_pair(e1, e2))) ++missing;
    }
  }
  return missing;
}

void ClothLayerCollider::refreshMasses(const ClothSolver& s) {
  const std::vector<float>& m = s.model().masses();
  for (int v = 0; v < s.vertexCount(); ++v) invMass_[v] = s.isPinned(v) ? 0.0f : 1.0f / m[v];
}

void ClothLayerCollider::computeDistanceBounds() {
  const int n = static_cast<int>(ref_.size());
  const float eta = params_.eta;
  const int nT = static_cast<int>(faces_.size()), nE = static_cast<int>(edges_.size() / 2);
  float maxEdge = 0.0f;
  for (int i = 0; i < nE; ++i) {
    maxEdge = std::max(maxEdge, (ref_[edges_[2 * i]] - ref_[edges_[2 * i + 1]]).norm());
  }
  if (layerCount_ < 2 && !params_.selfCollision) {  // nothing can collide
    std::fill(dlb_.begin(), dlb_.end(), kHugeReach);
    distanceBoundsUsed_ = true;
    return;
  }
  if (params_.selfCollision || layerCount_ > kMaxTransformLayers || n == 0) {
    std::fill(dlb_.begin(), dlb_.end(), 0.0f);
    distanceBoundsUsed_ = false;
    return;
  }
  distanceBoundsUsed_ = true;
  // Coarse Chebyshev distance transform of each layer's triangle boxes (bit rows along x,
  // one 3x3x3 dilation per distance unit), cells at least the longest edge so that a
  // vertex's one-ring lies in the 3x3x3 cells around it: at distance k (cells) from the
  // nearest occupied cell it is at least (k - 2) cells from that layer.
  float cell = std::max(maxEdge, eta + 2.0f * params_.reach) * 1.001f + 1e-6f;
  Vec4f lo = ref_[0], hi = ref_[0];
  for (int v = 0; v < n; ++v) lo = lo.cwiseMin(ref_[v]), hi = hi.cwiseMax(ref_[v]);
  BitGrid g;
  for (;;) {
    g.nx = static_cast<int>((hi[0] - lo[0]) / cell) + 1;
    g.ny = static_cast<int>((hi[1] - lo[1]) / cell) + 1;
    g.nz = static_cast<int>((hi[2] - lo[2]) / cell) + 1;
    if (static_cast<double>(g.nx) * g.ny * g.nz <= kMaxTransformCells) break;
    cell *= 1.5f;
  }
  g.words = (g.nx + 63) / 64;
  const float inv = 1.0f / cell;
  const int na[3] = {g.nx, g.ny, g.nz};
  auto cellOf = [&](float x, int a) {
    return std::clamp(static_cast<int>((x - lo[a]) * inv), 0, na[a] - 1);
  };
  const std::size_t cells = static_cast<std::size_t>(g.nx) * g.ny * g.nz;
  const int kMax = std::min(250, static_cast<int>(kTransformRange / cell) + 2);
  dist_.assign(cells * layerCount_, 255);
  const std::size_t words = g.size();
  const std::uint64_t lastMask =
      (g.nx % 64 == 0) ? ~std::uint64_t(0) : ((std::uint64_t(1) << (g.nx % 64)) - 1);
  auto cellIndex = [&](int x, int y, int z) {
    return (static_cast<std::size_t>(z) * g.ny + y) * g.nx + x;
  };
  for (int l = 0; l < layerCount_; ++l) {
    std::uint8_t* dist = dist_.data() + cells * l;
    occ_.assign(words, 0);
    bool any = false;
    for (int t = 0; t < nT; ++t) {
      if (layer_[faces_[t][0]] != l) continue;
      any = true;
      int c0[3], c1[3];
      for (int a = 0; a < 3; ++a) c0[a] = cellOf(triLo_[t][a], a), c1[a] = cellOf(triHi_[t][a], a);
      for (int z = c0[2]; z <= c1[2]; ++z)
        for (int y = c0[1]; y <= c1[1]; ++y)
          for (int x = c0[0]; x <= c1[0]; ++x) {
            occ_[g.row(y, z) + x / 64] |= std::uint64_t(1) << (x % 64);
            dist[cellIndex(x, y, z)] = 0;
          }
    }
    for (int v = 0; v < n; ++v) {  // vertices too (a layer may have vertices in no face)
      if (layer_[v] != l) continue;
      any = true;
      const int x = cellOf(ref_[v][0], 0), y = cellOf(ref_[v][1], 1), z = cellOf(ref_[v][2], 2);
      occ_[g.row(y, z) + x / 64] |= std::uint64_t(1) << (x % 64);
      dist[cellIndex(x, y, z)] = 0;
    }
    if (!any) continue;
    dilA_.resize(words);
    dilB_.resize(words);
    for (int k = 1; k <= kMax; ++k) {
      for (std::size_t r = 0; r < words; r += g.words) {  // along x
        for (int w = 0; w < g.words; ++w) {
          const std::uint64_t a = occ_[r + w];
          std::uint64_t b = a | (a << 1) | (a >> 1);
          if (w > 0) b |= occ_[r + w - 1] >> 63;
          if (w + 1 < g.words) b |= occ_[r + w + 1] << 63;
          if (w + 1 == g.words) b &= lastMask;
          dilA_[r + w] = b;
        }
      }
      for (int z = 0; z < g.nz; ++z)  // along y
        for (int y = 0; y < g.ny; ++y)
          for (int w = 0; w < g.words; ++w) {
            std::uint64_t b = dilA_[g.row(y, z) + w];
            if (y > 0) b |= dilA_[g.row(y - 1, z) + w];
            if (y + 1 < g.ny) b |= dilA_[g.row(y + 1, z) + w];
            dilB_[g.row(y, z) + w] = b;
          }
      bool grew = false;
      for (int z = 0; z < g.nz; ++z)  // along z, and the cells reached at distance k
        for (int y = 0; y < g.ny; ++y)
          for (int w = 0; w < g.words; ++w) {
            std::uint64_t b = dilB_[g.row(y, z) + w];
            if (z > 0) b |= dilB_[g.row(y, z - 1) + w];
            if (z + 1 < g.nz) b |= dilB_[g.row(y, z + 1) + w];
            std::uint64_t fresh = b & ~occ_[g.row(y, z) + w];
            if (fresh) grew = true;
            while (fresh) {
              const int bit = __builtin_ctzll(fresh);
              fresh &= fresh - 1;
              dist[cellIndex(64 * w + bit, y, z)] = static_cast<std::uint8_t>(k);
            }
            dilA_[g.row(y, z) + w] = b;
          }
      occ_.swap(dilA_);
      if (!grew) break;
    }
  }
  for (int v = 0; v < n; ++v) {
    const std::size_t c = cellIndex(cellOf(ref_[v][0], 0), cellOf(ref_[v][1], 1), cellOf(ref_[v][2], 2));
    int k = 255;
    for (int l = 0; l < layerCount_; ++l) {
      if (l != layer_[v]) k = std::min<int>(k, dist_[cells * l + c]);
    }
    // 255: not reached within kMax dilations (or no other layer): at least kMax + 1.
    const int kk = k == 255 ? kMax + 1 : k;
    dlb_[v] = static_cast<float>(std::max(0, kk - 2)) * cell;
  }
}

bool ClothLayerCollider::cellRange(const Vec4f& lo, const Vec4f& hi, float pad, int* c) const {
  for (int a = 0; a < 3; ++a) {
    const float l = (lo[a] - pad - gridMin_[a]) * invCell_;
    const float h = (hi[a] + pad - gridMin_[a]) * invCell_;
    if (h < 0.0f || l >= static_cast<float>(dims_[a])) return false;
    c[a] = std::max(0, static_cast<int>(l));
    c[3 + a] = std::min(dims_[a] - 1, static_cast<int>(h));
  }
  return true;
}

void ClothLayerCollider::fillGrid(LayerGrid& g, bool triangles) {
  const int count = triangles ? static_cast<int>(faces_.size()) : static_cast<int>(edges_.size() / 2);
  const std::vector<char>& active = triangles ? triActive_ : edgeActive_;
  const std::vector<Vec4f>& lo = triangles ? triLo_ : edgeLo_;
  const std::vector<Vec4f>& hi = triangles ? triHi_ : edgeHi_;
  const std::vector<float>& reach = triangles ? triReach_ : edgeReach_;
  const float half = 0.5f * params_.eta;
  const int buckets = gridLayers_ * cells_;
  g.start.assign(buckets + 1, 0);
  int c[6];
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      for (int b = 0; b < buckets; ++b) g.start[b + 1] += g.start[b];
      g.items.resize(g.start[buckets]);
      g.cursor.assign(g.start.begin(), g.start.end() - 1);
    }
    for (int it = 0; it < count; ++it) {
      if (!active[it]) continue;
      // The box inflated by the item's reach and half of eta (the query adds the rest).
      if (!cellRange(lo[it], hi[it], reach[it] + half, c)) continue;
      const int v = triangles ? faces_[it][0] : edges_[2 * it];
      const int base = gridLayerOf(layer_[v]) * cells_;
      for (int z = c[2]; z <= c[5]; ++z)
        for (int y = c[1]; y <= c[4]; ++y)
          for (int x = c[0]; x <= c[3]; ++x) {
            const int b = base + (z * dims_[1] + y) * dims_[0] + x;
            if (pass == 0) ++g.start[b + 1];
            else g.items[g.cursor[b]++] = it;
          }
    }
  }
}

void ClothLayerCollider::buildGrids() {
  const int nT = static_cast<int>(faces_.size()), nE = static_cast<int>(edges_.size() / 2);
  const float half = 0.5f * params_.eta;
  Vec4f lo = Vec4f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  bool any = false;
  double sumEdge = 0.0;
  int nEdge = 0;
  float maxPad = 0.0f;
  for (int t = 0; t < nT; ++t) {
    if (!triActive_[t]) continue;
    const float pad = triReach_[t] + half;
    lo = lo.cwiseMin(triLo_[t] - Vec4f::Constant(pad));
    hi = hi.cwiseMax(triHi_[t] + Vec4f::Constant(pad));
    maxPad = std::max(maxPad, pad);
    any = true;
  }
  for (int i = 0; i < nE; ++i) {
    if (!edgeActive_[i]) continue;
    const float pad = edgeReach_[i] + half;
    lo = lo.cwiseMin(edgeLo_[i] - Vec4f::Constant(pad));
    hi = hi.cwiseMax(edgeHi_[i] + Vec4f::Constant(pad));
    sumEdge += (edgeHi_[i] - edgeLo_[i]).norm();
    ++nEdge;
    any = true;
  }
  if (!any) {
    dims_[0] = dims_[1] = dims_[2] = 1;
    cells_ = 1;
    gridMin_ = Vec3f::Zero();
    invCell_ = 1.0f;
    triGrid_.start.assign(gridLayers_ + 1, 0);
    edgeGrid_.start.assign(gridLayers_ + 1, 0);
    triGrid_.items.clear();
    edgeGrid_.items.clear();
    vertGrid_.start.assign(gridLayers_ + 1, 0);
    vertGrid_.items.clear();
    return;
  }
  // Cells about the mean edge length plus the inflation: an item covers a few cells.
  float cell = std::max(static_cast<float>(nEdge > 0 ? sumEdge / nEdge : 0.0), 2.0f * maxPad);
  cell = std::max(cell, 1e-4f);
  for (;;) {
    double cells = 1.0;
    for (int a = 0; a < 3; ++a) {
      dims_[a] = static_cast<int>((hi[a] - lo[a]) / cell) + 1;
      cells *= dims_[a];
    }
    if (cells * gridLayers_ <= 4.0e6) break;
    cell *= 1.5f;
  }
  invCell_ = 1.0f / cell;
  gridMin_ = lo.head<3>();
  cells_ = dims_[0] * dims_[1] * dims_[2];
  fillGrid(triGrid_, true);
  fillGrid(edgeGrid_, false);
  fillVertexGrid();
}

void ClothLayerCollider::fillVertexGrid() {
  const int n = static_cast<int>(ref_.size());
  const float half = 0.5f * params_.eta;
  const int buckets = gridLayers_ * cells_;
  LayerGrid& g = vertGrid_;
  g.start.assign(buckets + 1, 0);
  int c[6];
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      for (int b = 0; b < buckets; ++b) g.start[b + 1] += g.start[b];
      g.items.resize(g.start[buckets]);
      g.cursor.assign(g.start.begin(), g.start.end() - 1);
    }
    for (int v = 0; v < n; ++v) {
      if (!vertActive_[v] || !cellRange(ref_[v], ref_[v], reach_[v] + half, c)) continue;
      const int base = gridLayerOf(layer_[v]) * cells_;
      for (int z = c[2]; z <= c[5]; ++z)
        for (int y = c[1]; y <= c[4]; ++y)
          for (int x = c[0]; x <= c[3]; ++x) {
            const int b = base + (z * dims_[1] + y) * dims_[0] + x;
            if (pass == 0) ++g.start[b + 1];
            else g.items[g.cursor[b]++] = v;
          }
    }
  }
}

void ClothLayerCollider::addVt(int p, int t, float d) {
  const Vec3i& f = faces_[t];
  vt_.push_back({p, f[0], f[1], f[2], d, {0.0f, 0.0f, 0.0f, 0.0f}, t, 0});
}

void ClothLayerCollider::addEe(int e1, int e2, float d) {
  ee_.push_back({edges_[2 * e1], edges_[2 * e1 + 1], edges_[2 * e2], edges_[2 * e2 + 1], d,
                 {0.0f, 0.0f, 0.0f, 0.0f}, e1, e2, 0});
}

void ClothLayerCollider::nearSearch() {
  const int n = static_cast<int>(ref_.size());
  const int nT = static_cast<int>(faces_.size()), nE = static_cast<int>(edges_.size() / 2);
  const float eta = params_.eta, half = 0.5f * eta;
  const bool self = params_.selfCollision;
  int c[6];
  // Vertex-triangle: every active vertex against the other layers' triangle lists.
  for (int p = 0; p < n; ++p) {
    if (grown_[p]) continue;
    if (!vertActive_[p] || !cellRange(ref_[p], ref_[p], reach_[p] + half, c)) continue;
    const Vec3f xp = toVec3(ref_[p]);
    const int mark = ++stampSerial_;
    if (self) markNear(p, -1);
    for (int gl = 0; gl < gridLayers_; ++gl) {
      if (gridLayers_ > 1 && !pairAllowed(layer_[p], gl)) continue;
      const int base = gl * cells_;
      for (int z = c[2]; z <= c[5]; ++z)
        for (int y = c[1]; y <= c[4]; ++y)
          for (int x = c[0]; x <= c[3]; ++x) {
            const int b = base + (z * dims_[1] + y) * dims_[0] + x;
            for (int i = triGrid_.start[b]; i < triGrid_.start[b + 1]; ++i) {
              const int t = triGrid_.items[i];
              if (stamp_[t] == mark) continue;
              stamp_[t] = mark;
              const Vec3i& f = faces_[t];
              if (!pairAllowed(layer_[p], layer_[f[0]])) continue;
              const float lim = eta + reach_[p] + triReach_[t];
              if (boxDist2(ref_[p], ref_[p], triLo_[t], triHi_[t]) > lim * lim) continue;
              if (self && (nearMarked(f[0]) || nearMarked(f[1]) || nearMarked(f[2]))) continue;
              Vec3f w;
              const Vec3f q = closestPointOnTriangle(xp, toVec3(ref_[f[0]]), toVec3(ref_[f[1]]),
                                                     toVec3(ref_[f[2]]), w);
              const float d2 = (q - xp).squaredNorm();
              if (d2 <= lim * lim) addVt(p, t, std::sqrt(d2));
            }
          }
    }
  }
  // Edge-edge: every active edge against the higher layers' edge lists (each pair once).
  for (int e1 = 0; e1 < nE; ++e1) {
    if (!edgeActive_[e1] || !cellRange(edgeLo_[e1], edgeHi_[e1], edgeReach_[e1] + half, c)) continue;
    const int p = edges_[2 * e1], q = edges_[2 * e1 + 1];
    const int l1 = layer_[p];
    const int mark = ++stampSerial_;
    if (self) markNear(p, q);
    for (int gl = gridLayers_ > 1 ? l1 : 0; gl < gridLayers_; ++gl) {
      if (gridLayers_ > 1 && gl == l1 && !self) continue;
      const int base = gl * cells_;
      for (int z = c[2]; z <= c[5]; ++z)
        for (int y = c[1]; y <= c[4]; ++y)
          for (int x = c[0]; x <= c[3]; ++x) {
            const int b = base + (z * dims_[1] + y) * dims_[0] + x;
            for (int i = edgeGrid_.start[b]; i < edgeGrid_.start[b + 1]; ++i) {
              const int e2 = edgeGrid_.items[i];
              if (stamp_[nT + e2] == mark) continue;
              stamp_[nT + e2] = mark;
              const int r = edges_[2 * e2], u = edges_[2 * e2 + 1];
              const int l2 = layer_[r];
              if (l2 < l1 || (l2 == l1 && (!self || e2 <= e1))) continue;  // each pair once
              const float lim = eta + edgeReach_[e1] + edgeReach_[e2];
              if (boxDist2(edgeLo_[e1], edgeHi_[e1], edgeLo_[e2], edgeHi_[e2]) > lim * lim) continue;
              if (self && (nearMarked(r) || nearMarked(u))) continue;
              float a, bb;
              const float d2 = segmentSegmentClosest(toVec3(ref_[p]), toVec3(ref_[q]),
                                                     toVec3(ref_[r]), toVec3(ref_[u]), a, bb);
              if (d2 <= lim * lim) addEe(e1, e2, std::sqrt(d2));
            }
          }
    }
  }
}

void ClothLayerCollider::grownSearch() {
  const int n = static_cast<int>(ref_.size());
  const int nT = static_cast<int>(faces_.size()), nE = static_cast<int>(edges_.size() / 2);
  const float eta = params_.eta;
  auto vt = [&](int p, int t) {
    const Vec3i& f = faces_[t];
    if (!pairAllowed(layer_[p], layer_[f[0]])) return;
    const float lim = eta + reach_[p] + triReach_[t];
    if (boxDist2(ref_[p], ref_[p], triLo_[t], triHi_[t]) > lim * lim) return;
    if (selfNearVt(p, f)) return;
    Vec3f w;
    const Vec3f xp = toVec3(ref_[p]);
    const Vec3f q = closestPointOnTriangle(xp, toVec3(ref_[f[0]]), toVec3(ref_[f[1]]),
                                           toVec3(ref_[f[2]]), w);
    const float d2 = (q - xp).squaredNorm();
    if (d2 <= lim * lim) addVt(p, t, std::sqrt(d2));
  };
  for (int p = 0; p < n; ++p) {
    if (!grown_[p]) continue;
    for (int t = 0; t < nT; ++t) vt(p, t);
  }
  for (int t = 0; t < nT; ++t) {
    if (!triGrown_[t]) continue;
    for (int p = 0; p < n; ++p) {
      if (!grown_[p]) vt(p, t);  // grown vertices were paired with every triangle above
    }
  }
  for (int e1 = 0; e1 < nE; ++e1) {
    if (!edgeGrown_[e1]) continue;
    const int p = edges_[2 * e1], q = edges_[2 * e1 + 1];
    for (int e2 = 0; e2 < nE; ++e2) {
      if (e2 == e1 || (edgeGrown_[e2] && e2 < e1)) continue;  // each grown pair once
      const int r = edges_[2 * e2], u = edges_[2 * e2 + 1];
      if (!pairAllowed(layer_[p], layer_[r])) continue;
      const float lim = eta + edgeReach_[e1] + edgeReach_[e2];
      if (boxDist2(edgeLo_[e1], edgeHi_[e1], edgeLo_[e2], edgeHi_[e2]) > lim * lim) continue;
      if (selfNearEe(p, q, r, u)) continue;
      float a, b;
      const float d2 = segmentSegmentClosest(toVec3(ref_[p]), toVec3(ref_[q]), toVec3(ref_[r]),
                                             toVec3(ref_[u]), a, b);
      if (d2 <= lim * lim) addEe(std::min(e1, e2), std::max(e1, e2), std::sqrt(d2));
    }
  }
}

void ClothLayerCollider::search(const std::vector<Vec4f>& ref, const std::vector<Vec4f>* x1,
                                const Vec4f& u1) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(ref_.size());
  const int nT = static_cast<int>(faces_.size()), nE = static_cast<int>(edges_.size() / 2);
  const float eta = params_.eta;
  framesSinceSearch_ = 0;
  if (stampSerial_ > (1 << 30)) {  // the stamps start over
    stampSerial_ = 0;
    std::fill(stamp_.begin(), stamp_.end(), 0);
    std::fill(vertStamp_.begin(), vertStamp_.end(), 0);
  }
  std::copy(ref.begin(), ref.end(), ref_.begin());
  for (int t = 0; t < nT; ++t) {
    const Vec3i& f = faces_[t];
    triLo_[t] = ref_[f[0]].cwiseMin(ref_[f[1]]).cwiseMin(ref_[f[2]]);
    triHi_[t] = ref_[f[0]].cwiseMax(ref_[f[1]]).cwiseMax(ref_[f[2]]);
  }
  for (int i = 0; i < nE; ++i) {
    edgeLo_[i] = ref_[edges_[2 * i]].cwiseMin(ref_[edges_[2 * i + 1]]);
    edgeHi_[i] = ref_[edges_[2 * i]].cwiseMax(ref_[edges_[2 * i + 1]]);
  }
  computeDistanceBounds();
  // Reaches: the adapted motion reach, the distance-transform one for far vertices, and
  // for a vertex that moves farther within this very step, that motion ("grown").
  long grownCount = 0;
  float rmotMax = 0.0f;
  for (int v = 0; v < n; ++v) {
    if (violated_[v]) rmot_[v] = std::min(params_.maxReach, 2.0f * rmot_[v]);
    violated_[v] = 0;
    // (dlb - 2 B: the local re-searches may move the reference positions by B.)
    reach_[v] = std::max(rmot_[v], 0.45f * (dlb_[v] - 2.0f * params_.localBudget - eta));
    grown_[v] = 0;
    if (x1 != nullptr) {
      const float m = ((*x1)[v] - ref_[v] - u1).norm();
      if (m > reach_[v]) {
        reach_[v] = m * 1.01f + 1e-6f;
        grown_[v] = 1;
        ++grownCount;
      }
    }
    if (!grown_[v]) rmotMax = std::max(rmotMax, rmot_[v]);
    reach2_[v] = reach_[v] * reach_[v];
    pathLength_[v] = 0.0f;
    pathRef_[v] = 0.0f;
  }
  std::copy(ref_.begin(), ref_.end(), searchRef_.begin());
  // A primitive has pairs only if its distance to the other layers D <= eta + 1.82 (its
  // motion reach + the largest one) (see the class comment); D >= dlb of each vertex.
  const float budget2 = 2.0f * params_.localBudget;
  rmotMax_ = std::max(rmotMax, params_.reach);
  reachGrowth_ = 0.0f;
  auto active = [&](float dl, float rm) { return dl <= eta + 2.0f * (rm + rmotMax) + budget2; };
  for (int v = 0; v < n; ++v) vertActive_[v] = !grown_[v] && active(dlb_[v], rmot_[v]);
  for (int t = 0; t < nT; ++t) {
    const Vec3i& f = faces_[t];
    triReach_[t] = std::max({reach_[f[0]], reach_[f[1]], reach_[f[2]]});
    triGrown_[t] = grown_[f[0]] | grown_[f[1]] | grown_[f[2]];
    triActive_[t] = !triGrown_[t] &&
                    active(std::max({dlb_[f[0]], dlb_[f[1]], dlb_[f[2]]}),
                           std::max({rmot_[f[0]], rmot_[f[1]], rmot_[f[2]]}));
  }
  for (int i = 0; i < nE; ++i) {
    const int a = edges_[2 * i], b = edges_[2 * i + 1];
    edgeReach_[i] = std::max(reach_[a], reach_[b]);
    edgeGrown_[i] = grown_[a] | grown_[b];
    edgeActive_[i] = !edgeGrown_[i] &&
                     active(std::max(dlb_[a], dlb_[b]), std::max(rmot_[a], rmot_[b]));
  }
  vt_.clear();
  ee_.clear();
  buildGrids();
  nearSearch();
  if (grownCount > 0) grownSearch();
  rebuildPairLists();
  // The common translation is the mean motion of the vertices in pairs (all if none).
  std::fill(meanWeight_.begin(), meanWeight_.end(), 0.0f);
  for (const VtPair& k : vt_) meanWeight_[k.p] = meanWeight_[k.a] = meanWeight_[k.b] = meanWeight_[k.c] = 1.0f;
  for (const EePair& k : ee_) meanWeight_[k.p] = meanWeight_[k.q] = meanWeight_[k.r] = meanWeight_[k.s] = 1.0f;
  meanCount_ = 0.0f;
  for (float w : meanWeight_) meanCount_ += w;
  if (meanCount_ == 0.0f) {
    std::fill(meanWeight_.begin(), meanWeight_.end(), 1.0f);
    meanCount_ = static_cast<float>(n);
  }
  ++searches_;
  ++frame_.searches;
  countCandidates();
  frame_.grownVertices = grownCount;
  frame_.searchSeconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void ClothLayerCollider::beginFrame(ClothSolver& s) {
  frame_ = ClothCcdStats{};
  refreshMasses(s);
  // The cache stays valid across frames (every step checks it); a full search refreshes
  // it every framesPerSearch frames, or when the positions were changed outside the steps.
  const std::vector<Vec4f>& X = s.state().x;
  bool fresh = searches_ > 0 && ++framesSinceSearch_ < params_.framesPerSearch &&
               X.size() == lastX_.size();
  if (fresh) {
    for (std::size_t v = 0; v < X.size() && fresh; ++v) fresh = X[v] == lastX_[v];
  }
  if (fresh) return;
  for (float& r : rmot_) r = std::max(params_.reach, 0.75f * r);
  search(X, nullptr, Vec4f::Zero());
  u0_ = Vec4f::Zero();
  framesSinceSearch_ = 0;
}

void ClothLayerCollider::endFrame(ClothSolver& s) {
  // Where the frame ended: a later beginFrame sees whether the positions were changed.
  lastX_ = s.state().x;
}

bool ClothLayerCollider::checkReach(const std::vector<Vec4f>& x0, const std::vector<Vec4f>& x1) {
  const int n = static_cast<int>(ref_.size());
  const Vec4f du = uStep_, u1 = u0_ + uStep_;
  u1_ = u1;
  bool ok = true;
  Vec4f sum = Vec4f::Zero();
  for (int v = 0; v < n; ++v) {
    // x0 is the last step's end, checked there (this must be the last hook to move x).
    const float m2 = (x1[v] - ref_[v] - u1).squaredNorm();
    const Vec4f d = x1[v] - x0[v];
    pathLength_[v] += (d - du).norm();
    if (m2 > reach2_[v]) ok = false, violated_[v] = 1;
    sum += meanWeight_[v] * d;
  }
  // The common motion of the next step is predicted from this one's mean.
  uStep_ = meanCount_ > 0.0f ? Vec4f(sum / meanCount_) : Vec4f::Zero();
  return ok;
}

Vec3f ClothLayerCollider::vertexNormal(const std::vector<Vec4f>& x, int v) const {
  Vec3f nrm = Vec3f::Zero();
  for (int i = vertFaceStart_[v]; i < vertFaceStart_[v + 1]; ++i) {
    const Vec3i& f = faces_[vertFaces_[i]];
    nrm += toVec3(x[f[1]] - x[f[0]]).cross(toVec3(x[f[2]] - x[f[0]]));
  }
  const float len = nrm.norm();
  return len > 0.0f ? Vec3f(nrm / len) : Vec3f::Zero();
}

Vec3f ClothLayerCollider::edgeNormal(const std::vector<Vec4f>& x, int e) const {
  Vec3f nrm = Vec3f::Zero();
  for (int k = 0; k < 2; ++k) {
    const int t = edgeFaces_[2 * e + k];
    if (t < 0) continue;
    const Vec3i& f = faces_[t];
    nrm += toVec3(x[f[1]] - x[f[0]]).cross(toVec3(x[f[2]] - x[f[0]])).normalized();
  }
  const float len = nrm.norm();
  return len > 0.0f ? Vec3f(nrm / len) : Vec3f::Zero();
}

int ClothLayerCollider::edgeId(int a, int b) const {
  const int lo = std::min(a, b), hi = std::max(a, b);
  for (int i = vertEdgeStart_[lo]; i < vertEdgeStart_[lo + 1]; ++i) {
    const int e = vertEdges_[i];
    if (edges_[2 * e] == lo && edges_[2 * e + 1] == hi) return e;
  }
  return -1;
}

int ClothLayerCollider::resolveInversions(ClothSolver& s, float depth, int iterations) {
  std::vector<Vec4f>& X = s.state().x;
  const int n = s.vertexCount(), nT = static_cast<int>(faces_.size());
  const float eta = params_.eta;
  if (n == 0 || nT == 0 || (layerCount_ < 2)) return 0;
  float maxEdge = 0.0f;
  for (std::size_t i = 0; i < edges_.size(); i += 2) {
    maxEdge = std::max(maxEdge, (X[edges_[i]] - X[edges_[i + 1]]).norm());
  }
  std::vector<int> start, items, stamp(nT, -1);
  std::vector<Vec4f> lo(nT), hi(nT);
  int moves = 0;
  for (int it = 0; it < iterations; ++it) {
    // A grid over the triangles at the current positions.
    Vec4f gmin = X[0], gmax = X[0];
    for (int v = 0; v < n; ++v) gmin = gmin.cwiseMin(X[v]), gmax = gmax.cwiseMax(X[v]);
    float cell = std::max(depth, maxEdge) + 1e-6f;
    int dims[3];
    for (;;) {
      double cells = 1.0;
      for (int a = 0; a < 3; ++a) cells *= (dims[a] = static_cast<int>((gmax[a] - gmin[a]) / cell) + 1);
      if (cells <= 2.0e6) break;
      cell *= 1.5f;
    }
    const float inv = 1.0f / cell;
    auto cellOf = [&](float x, int a) {
      return std::clamp(static_cast<int>((x - gmin[a]) * inv), 0, dims[a] - 1);
    };
    const int nCells = dims[0] * dims[1] * dims[2];
    start.assign(nCells + 1, 0);
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<int> cursor;
      if (pass == 1) {
        for (int c = 0; c < nCells; ++c) start[c + 1] += start[c];
        items.resize(start[nCells]);
        cursor.assign(start.begin(), start.end() - 1);
      }
      for (int t = 0; t < nT; ++t) {
        const Vec3i& f = faces_[t];
        if (pass == 0) {
          lo[t] = X[f[0]].cwiseMin(X[f[1]]).cwiseMin(X[f[2]]);
          hi[t] = X[f[0]].cwiseMax(X[f[1]]).cwiseMax(X[f[2]]);
        }
        for (int z = cellOf(lo[t][2], 2); z <= cellOf(hi[t][2], 2); ++z)
          for (int y = cellOf(lo[t][1], 1); y <= cellOf(hi[t][1], 1); ++y)
            for (int x = cellOf(lo[t][0], 0); x <= cellOf(hi[t][0], 0); ++x) {
              const int c = (z * dims[1] + y) * dims[0] + x;
              if (pass == 0) ++start[c + 1];
              else items[cursor[c]++] = t;
            }
      }
    }
    std::fill(stamp.begin(), stamp.end(), -1);
    int movedNow = 0;
    for (int p = 0; p < n; ++p) {
      const Vec3f xp = toVec3(X[p]);
      float best = depth * depth;
      int bestT = -1;
      Vec3f bestW = Vec3f::Zero(), bestQ = Vec3f::Zero();
      for (int z = cellOf(xp[2] - depth, 2); z <= cellOf(xp[2] + depth, 2); ++z)
        for (int y = cellOf(xp[1] - depth, 1); y <= cellOf(xp[1] + depth, 1); ++y)
          for (int x = cellOf(xp[0] - depth, 0); x <= cellOf(xp[0] + depth, 0); ++x) {
            const int c = (z * dims[1] + y) * dims[0] + x;
            for (int i = start[c]; i < start[c + 1]; ++i) {
              const int t = items[i];
              if (stamp[t] == p) continue;
              stamp[t] = p;
              const Vec3i& f = faces_[t];
              if (layer_[f[0]] == layer_[p]) continue;
              if (boxDist2(X[p], X[p], lo[t], hi[t]) > best) continue;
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
      const Vec3i& f = faces_[bestT];
      // The closest feature and its (pseudo-)normal; none on the other garment's border.
      Vec3f nrm;
      int zeros = 0, zk = -1, corner = -1;
      for (int k = 0; k < 3; ++k) {
        if (bestW[k] <= 0.0f) ++zeros, zk = k;
        if (bestW[k] >= 1.0f) corner = f[k];
      }
      if (corner >= 0) {
        if (borderVertex_[corner]) continue;
        nrm = vertexNormal(X, corner);
      } else if (zeros == 1) {
        const int e = edgeId(f[(zk + 1) % 3], f[(zk + 2) % 3]);
        if (e < 0 || edgeFaces_[2 * e + 1] < 0) continue;
        nrm = edgeNormal(X, e);
      } else {
        nrm = toVec3(X[f[1]] - X[f[0]]).cross(toVec3(X[f[2]] - X[f[0]])).normalized();
      }
      if (!(nrm.squaredNorm() > 0.0f)) continue;
      if (!(vertexNormal(X, p).dot(nrm) > params_.layerOrderMinCos)) continue;  // not stacked
      const float d = (xp - bestQ).dot(nrm);
      if (layer_[p] > layer_[f[0]]) {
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

bool ClothLayerCollider::respond(ClothSolver& s, const int* idx, const float* c,
                                 const Vec3f& normal, int sideHint, bool ordered, long pass,
                                 int splitAt, int lowerPart) {
  const std::vector<Vec4f>& X0 = *x0_;
  std::vector<Vec4f>& X1 = *x1_;
  const Vec4f n4 = toVec4(normal);
  float d0 = 0.0f, d1 = 0.0f, wsum = 0.0f;
  float w[4];  // inverse masses, the lower layer's scaled in an ordered hit
  for (int k = 0; k < 4; ++k) {
    const bool lower = ordered && (lowerPart == 0 ? k < splitAt : lowerPart == 1 && k >= splitAt);
    w[k] = invMass_[idx[k]] * (lower ? params_.lowerLayerWeight : 1.0f);
    d0 += c[k] * X0[idx[k]].dot(n4);
    d1 += c[k] * X1[idx[k]].dot(n4);
    wsum += c[k] * c[k] * w[k];
  }
  if (!(wsum > 0.0f)) return false;
  const float side = sideHint != 0 ? static_cast<float>(sideHint) : (d0 >= 0.0f ? 1.0f : -1.0f);
  const float eta = params_.eta;  // the response's target (detection: eta / hysteresis)
  if (side * d1 >= eta) return false;  // already separated on its side
  const float lambda = (side * eta - d1) / wsum;
  std::vector<Vec4f>& V = s.state().v;
  float vn = 0.0f;
  for (int k = 0; k < 4; ++k) {
    const int v = idx[k];
    const float move = c[k] * w[k] * lambda;
    X1[v] += move * n4;
    vn += c[k] * V[v].dot(n4);
    if (move != 0.0f) {
      pathLength_[v] += std::abs(move);  // |n| = 1
      if ((X1[v] - ref_[v] - u1_).squaredNorm() > reach2_[v]) outOfReach_ = true, violated_[v] = 1;
      if (touched_[v] != pass) touched_[v] = pass, movedNow_.push_back(v);
    }
  }
  if (side * vn < 0.0f) {  // approaching: inelastic impulse, relative normal velocity 0
    const float mu = vn / wsum;
    for (int k = 0; k < 4; ++k) V[idx[k]] -= (c[k] * w[k] * mu) * n4;
  }
  ++hits_;
  ++frame_.hits;
  return true;
}

int ClothLayerCollider::filterVt(VtPair& k, FilterCounts& n) const {
  const std::vector<Vec4f>& X0 = *x0_;
  const std::vector<Vec4f>& X1 = *x1_;
  const float* L = pathLength_.data();
  const float eta = detectionDistance();
  // Moved since the base by at most the path lengths since then: still apart?
  const float moved = (L[k.p] - k.lb[0]) +
                      std::max({L[k.a] - k.lb[1], L[k.b] - k.lb[2], L[k.c] - k.lb[3]});
  if (k.d - moved > eta) return kSkip;
  ++n.bound;
  // The cheap tests; each also gives a lower bound of the distance now (x1), to re-base.
  float dNow = k.d - moved;
  const Vec4f pLo = X0[k.p].cwiseMin(X1[k.p]), pHi = X0[k.p].cwiseMax(X1[k.p]);
  const Vec4f tLo = X0[k.a].cwiseMin(X1[k.a]).cwiseMin(X0[k.b]).cwiseMin(X1[k.b])
                        .cwiseMin(X0[k.c]).cwiseMin(X1[k.c]);
  const Vec4f tHi = X0[k.a].cwiseMax(X1[k.a]).cwiseMax(X0[k.b]).cwiseMax(X1[k.b])
                        .cwiseMax(X0[k.c]).cwiseMax(X1[k.c]);
  float k3 = 0.0f, n11 = 0.0f;
  if (sweptBoxesApart(pLo, pHi, tLo, tHi, eta)) {
    const Vec4f lo = X1[k.a].cwiseMin(X1[k.b]).cwiseMin(X1[k.c]);
    const Vec4f hi = X1[k.a].cwiseMax(X1[k.b]).cwiseMax(X1[k.c]);
    dNow = std::max(dNow, std::sqrt(boxDist2(X1[k.p], X1[k.p], lo, hi)));
  } else if (noCoplanarity(X0[k.b] - X0[k.a], X0[k.c] - X0[k.a], X0[k.p] - X0[k.a],
                           X1[k.b] - X1[k.a], X1[k.c] - X1[k.a], X1[k.p] - X1[k.a], k3, n11)) {
    if (n11 > 0.0f) dNow = std::max(dNow, std::abs(k3) / n11);  // distance to the plane
    if (dNow <= eta) return kProximityOnly;  // no crossing, but maybe close at the end
  } else {
    return kCubic;  // the cubic decides
  }
  // Re-base on the distance now (the end of this step) and the path lengths now; later
  // corrections add to the path lengths.
  if (stepSerial_ >= k.holdUntil) {
    ++n.rebases;
    k.d = dNow;
    k.lb[0] = L[k.p], k.lb[1] = L[k.a], k.lb[2] = L[k.b], k.lb[3] = L[k.c];
    if (k.d - eta < kRestingSlack) k.holdUntil = stepSerial_ + kRestingHold;
  }
  return kSkip;
}

int ClothLayerCollider::filterEe(EePair& k, FilterCounts& n) const {
  const std::vector<Vec4f>& X0 = *x0_;
  const std::vector<Vec4f>& X1 = *x1_;
  const float* L = pathLength_.data();
  const float eta = detectionDistance();
  const float moved = std::max(L[k.p] - k.lb[0], L[k.q] - k.lb[1]) +
                      std::max(L[k.r] - k.lb[2], L[k.s] - k.lb[3]);
  if (k.d - moved > eta) return kSkip;
  ++n.bound;
  float dNow = k.d - moved;
  const Vec4f aLo = X0[k.p].cwiseMin(X1[k.p]).cwiseMin(X0[k.q]).cwiseMin(X1[k.q]);
  const Vec4f aHi = X0[k.p].cwiseMax(X1[k.p]).cwiseMax(X0[k.q]).cwiseMax(X1[k.q]);
  const Vec4f bLo = X0[k.r].cwiseMin(X1[k.r]).cwiseMin(X0[k.s]).cwiseMin(X1[k.s]);
  const Vec4f bHi = X0[k.r].cwiseMax(X1[k.r]).cwiseMax(X0[k.s]).cwiseMax(X1[k.s]);
  float k3 = 0.0f, n11 = 0.0f;
  if (sweptBoxesApart(aLo, aHi, bLo, bHi, eta)) {
    dNow = std::max(dNow, std::sqrt(boxDist2(X1[k.p].cwiseMin(X1[k.q]), X1[k.p].cwiseMax(X1[k.q]),
                                             X1[k.r].cwiseMin(X1[k.s]), X1[k.r].cwiseMax(X1[k.s]))));
  } else if (noCoplanarity(X0[k.q] - X0[k.p], X0[k.s] - X0[k.r], X0[k.r] - X0[k.p],
                           X1[k.q] - X1[k.p], X1[k.s] - X1[k.r], X1[k.r] - X1[k.p], k3, n11)) {
    if (n11 > 0.0f) dNow = std::max(dNow, std::abs(k3) / n11);  // distance of the lines
    if (dNow <= eta) return kProximityOnly;
  } else {
    return kCubic;
  }
  if (stepSerial_ >= k.holdUntil) {
    ++n.rebases;
    k.d = dNow;
    k.lb[0] = L[k.p], k.lb[1] = L[k.q], k.lb[2] = L[k.r], k.lb[3] = L[k.s];
    if (k.d - eta < kRestingSlack) k.holdUntil = stepSerial_ + kRestingHold;
  }
  return kSkip;
}

bool ClothLayerCollider::exactVt(ClothSolver& s, VtPair& k, long pass, bool mayCross) {
  const std::vector<Vec4f>& X0 = *x0_;
  const std::vector<Vec4f>& X1 = *x1_;
  const float eta = detectionDistance();
  ++(mayCross ? frame_.narrowTests : frame_.proximityTests);
  bool hit = false;
  CcdHit h;
  const Vec3f p1 = toVec3(X1[k.p]), a1 = toVec3(X1[k.a]), b1 = toVec3(X1[k.b]), c1 = toVec3(X1[k.c]);
  bool found = mayCross && vertexTriangleImpact(toVec3(X0[k.p]), toVec3(X0[k.a]), toVec3(X0[k.b]),
                                                toVec3(X0[k.c]), p1, a1, b1, c1, eta, h);
  int side = 0;
  bool proximity = false;
  if (!found) {
    // No crossing in the step: a proximity at its end (the point inside the triangle;
    // edges and corners are the edge pairs'), kept on the side it is on.
    Vec3f w;
    const Vec3f q = closestPointOnTriangle(p1, a1, b1, c1, w);
    const Vec3f nrm = (b1 - a1).cross(c1 - a1);
    if ((q - p1).squaredNorm() < eta * eta && w.minCoeff() > 0.0f && nrm.squaredNorm() > 0.0f) {
      h.t = 1.0;
      h.weights = w;
      h.normal = nrm.normalized();
      side = (p1 - q).dot(h.normal) >= 0.0f ? 1 : -1;
      found = proximity = true;
    }
  }
  if (found) {
    bool ordered = false;
    if (params_.layerOrder && layer_[k.p] != layer_[k.a]) {
      // The triangle's normal is its garment's outward side.
      if (vertexNormal(X1, k.p).dot(h.normal) > params_.layerOrderMinCos) {
        side = layer_[k.p] > layer_[k.a] ? 1 : -1;
        ordered = true;
      }
    }
    const int idx[4] = {k.p, k.a, k.b, k.c};
    const float cw[4] = {1.0f, -h.weights[0], -h.weights[1], -h.weights[2]};
    // The lower part: the vertex (0) if its layer is below the triangle's, else (1).
    hit = respond(s, idx, cw, h.normal, side, ordered, pass, 1,
                  layer_[k.p] < layer_[k.a] ? 0 : 1);
    if (hit && proximity) ++frame_.proximityHits;
  }
  ++frame_.rebases;
  Vec3f w;
  const Vec3f xp = toVec3(X1[k.p]);
  k.d = (closestPointOnTriangle(xp, toVec3(X1[k.a]), toVec3(X1[k.b]), toVec3(X1[k.c]), w) - xp)
            .norm();
  const float* L = pathLength_.data();
  k.lb[0] = L[k.p], k.lb[1] = L[k.a], k.lb[2] = L[k.b], k.lb[3] = L[k.c];
  if (k.d - eta < kRestingSlack) k.holdUntil = stepSerial_ + kRestingHold;
  return hit;
}

bool ClothLayerCollider::exactEe(ClothSolver& s, EePair& k, long pass, bool mayCross) {
  const std::vector<Vec4f>& X0 = *x0_;
  const std::vector<Vec4f>& X1 = *x1_;
  const float eta = detectionDistance();
  ++(mayCross ? frame_.narrowTests : frame_.proximityTests);
  bool hit = false;
  CcdHit h;
  const Vec3f p1 = toVec3(X1[k.p]), q1 = toVec3(X1[k.q]), r1 = toVec3(X1[k.r]), s1 = toVec3(X1[k.s]);
  bool found = mayCross && edgeEdgeImpact(toVec3(X0[k.p]), toVec3(X0[k.q]), toVec3(X0[k.r]),
                                          toVec3(X0[k.s]), p1, q1, r1, s1, eta, h);
  int side = 0;
  bool proximity = false;
  if (!found) {
    // A proximity at the step's end: along the closest points, edge 1 to edge 2.
    float a, b;
    if (segmentSegmentClosest(p1, q1, r1, s1, a, b) < eta * eta) {
      const Vec3f d = (r1 + b * (s1 - r1)) - (p1 + a * (q1 - p1));
      if (d.squaredNorm() > 1e-24f) {
        h.t = 1.0;
        h.weights = Vec3f(a, b, 0.0f);
        h.normal = d.normalized();
        side = 1;
        found = proximity = true;
      }
    }
  }
  if (found) {
    bool ordered = false;
    if (params_.layerOrder && layer_[k.p] != layer_[k.r]) {
      const Vec3f n1 = edgeNormal(X1, k.e1), n2 = edgeNormal(X1, k.e2);
      if (n1.dot(n2) > params_.layerOrderMinCos) {
        const Vec3f mean = n1 + n2;
        const float align = h.normal.dot(mean) / std::max(mean.norm(), 1e-20f);
        if (std::abs(align) >= kMinLayerAlignment) {
          // The normal points from edge 1 to edge 2; the upper edge goes to the mean
          // normal's side of the lower one.
          const int up = layer_[k.r] > layer_[k.p] ? 1 : -1;
          side = (align > 0.0f ? 1 : -1) * up;
          ordered = true;
        }
      }
    }
    const float a = h.weights[0], b = h.weights[1];
    const int idx[4] = {k.p, k.q, k.r, k.s};
    const float cw[4] = {-(1.0f - a), -a, 1.0f - b, b};
    hit = respond(s, idx, cw, h.normal, side, ordered, pass, 2,
                  layer_[k.p] < layer_[k.r] ? 0 : 1);
    if (hit && proximity) ++frame_.proximityHits;
  }
  ++frame_.rebases;
  float a, b;
  k.d = std::sqrt(segmentSegmentClosest(toVec3(X1[k.p]), toVec3(X1[k.q]), toVec3(X1[k.r]),
                                        toVec3(X1[k.s]), a, b));
  const float* L = pathLength_.data();
  k.lb[0] = L[k.p], k.lb[1] = L[k.q], k.lb[2] = L[k.r], k.lb[3] = L[k.s];
  if (k.d - eta < kRestingSlack) k.holdUntil = stepSerial_ + kRestingHold;
  return hit;
}

int ClothLayerCollider::narrowPass(ClothSolver& s, bool onlyTouched, long pass) {
  int hitsHere = 0;
  if (!onlyTouched) {
    // Every pair: the filters (read-only but for each pair's own base) run in parallel on
    // fixed chunks; the pairs left for the cubic are then tested and resolved serially in
    // index order (vertex-triangle, then edge-edge): the same for any thread count.
    const int nVt = static_cast<int>(vt_.size()), nAll = nVt + static_cast<int>(ee_.size());
    const int chunks = (nAll + kFilterChunk - 1) / kFilterChunk;
    if (static_cast<int>(chunkExact_.size()) < chunks) chunkExact_.resize(chunks);
    chunkCounts_.assign(chunks, FilterCounts{});
    auto run = [&](int c) {
      std::vector<int>& out = chunkExact_[c];
      out.clear();
      FilterCounts& n = chunkCounts_[c];
      const int end = std::min(nAll, (c + 1) * kFilterChunk);
      for (int i = c * kFilterChunk; i < end; ++i) {
        const int r = i < nVt ? filterVt(vt_[i], n) : filterEe(ee_[i - nVt], n);
        if (r != kSkip) out.push_back(r == kCubic ? i : ~i);  // ~i: proximity only
      }
    };
    if (chunks > 1) {
      tbb::parallel_for(tbb::blocked_range<int>(0, chunks, 1),
                        [&](const tbb::blocked_range<int>& r) {
                          for (int c = r.begin(); c < r.end(); ++c) run(c);
                        });
    } else if (chunks == 1) {
      run(0);
    }
    for (int c = 0; c < chunks; ++c) {
      frame_.boundTests += chunkCounts_[c].bound;
      frame_.rebases += chunkCounts_[c].rebases;
      for (int code : chunkExact_[c]) {
        const bool mayCross = code >= 0;
        const int i = mayCross ? code : ~code;
        hitsHere += i < nVt ? exactVt(s, vt_[i], pass, mayCross)
                            : exactEe(s, ee_[i - nVt], pass, mayCross);
      }
    }
    return hitsHere;
  }
  // The pairs of the vertices moved in the last pass (in the deterministic order of the
  // moves), filtered and tested one by one.
  touchedVt_.clear();
  touchedEe_.clear();
  for (int v : movedLast_) {
    for (int i = vertVtStart_[v]; i < vertVtStart_[v + 1]; ++i) {
      const int k = vertVt_[i];
      if (vtStamp_[k] != pass) vtStamp_[k] = pass, touchedVt_.push_back(k);
    }
    for (int i = vertEeStart_[v]; i < vertEeStart_[v + 1]; ++i) {
      const int k = vertEe_[i];
      if (eeStamp_[k] != pass) eeStamp_[k] = pass, touchedEe_.push_back(k);
    }
  }
  movedLast_.clear();
  FilterCounts n;
  for (int k : touchedVt_) {
    const int r = filterVt(vt_[k], n);
    if (r != kSkip) hitsHere += exactVt(s, vt_[k], pass, r == kCubic);
  }
  for (int k : touchedEe_) {
    const int r = filterEe(ee_[k], n);
    if (r != kSkip) hitsHere += exactEe(s, ee_[k], pass, r == kCubic);
  }
  frame_.boundTests += n.bound;
  frame_.rebases += n.rebases;
  return hitsHere;
}

void ClothLayerCollider::afterStep(ClothSolver& s, int) {
  const std::vector<Vec4f>& X0 = s.previousPositions();
  std::vector<Vec4f>& X1 = s.state().x;
  x0_ = &X0;
  x1_ = &X1;
  ++stepSerial_;
  // A search at the step's start (u = 0 there) whose reaches cover this step's motion.
  auto researchHere = [&](const Vec4f& u1) {
    refreshMasses(s);
    search(X0, &X1, u1);
    u0_ = Vec4f::Zero();
    const Vec4f step = uStep_;
    uStep_ = u1;
    checkReach(X0, X1);  // the path lengths of this step (u1 as the step's motion)
    uStep_ = step;
  };
  const auto tc0 = std::chrono::steady_clock::now();
  const bool okReach = checkReach(X0, X1);
  frame_.checkSeconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - tc0).count();
  const Vec4f stepMotion = uStep_;  // this step's mean motion: the next step's prediction
  if (!okReach && !localSearch(X0, X1)) researchHere(stepMotion);
  const auto tn0 = std::chrono::steady_clock::now();
  outOfReach_ = false;
  int researches = 0;
  int hitsLast = 0;
  movedNow_.clear();
  for (int pass = 0; pass < params_.maxPasses; ++pass) {
    ++passSerial_;  // touched_ holds the serial of the pass that last moved a vertex
    movedLast_.swap(movedNow_);
    movedNow_.clear();
    hitsLast = narrowPass(s, pass > 0, passSerial_);
    if (outOfReach_ && researches < 2) {
      // A correction left a vertex's reach: search again and test everything anew.
      ++researches;
      ++frame_.correctionSearches;
      outOfReach_ = false;
      if (!localSearch(X0, X1)) researchHere(u1_ - u0_);
      ++passSerial_;
      movedNow_.clear();
      hitsLast = narrowPass(s, false, passSerial_);
    }
    if (hitsLast == 0) break;
  }
  frame_.narrowSeconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - tn0).count();
  if (hitsLast > 0) {
    ++unresolved_;
    ++frame_.unresolvedSteps;
  }
  u0_ = u1_;
  uStep_ = stepMotion;
}

}  // namespace simulcap
