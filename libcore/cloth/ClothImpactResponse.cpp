#include "cloth/ClothImpactResponse.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "cloth/BodyCollision.h"
#include "cloth/CcdKernels.h"
#include "cloth/ClothSolver.h"

namespace simulcap {
namespace {

/// Edge-edge contact normals this close to tangential (|n . N| below it, N the mean surface
/// normal of the two edges) are not oriented by the layer order: the edges cross side by
/// side rather than one over the other, and the side they came from is kept.
constexpr float kMinLayerAlignment = 0.3f;
/// Guard of the normalisation of that mean normal (two opposed unit normals sum to ~0).
constexpr float kMinMeanNormal = 1e-20f;
/// A pair re-based to less than this slack (m) over the detection distance is resting: it
/// is not re-based again for kRestingHold steps (its tests still run every step), so that
/// a contact held at the distance does not re-base, and re-enter the filters, every step.
constexpr float kRestingSlack = 0.0005f;
constexpr int kRestingHold = 8;
/// Pairs per chunk of the parallel filter pass (fixed: the same chunks for any thread
/// count; ~30 us of filters each, well above TBB's per-task cost).
constexpr int kFilterChunk = 1024;

}  // namespace

ClothImpactResponse::ClothImpactResponse(const ClothCcdParams& params, int vertexCount)
    : params_(params), inverseMass_(vertexCount), movedInPass_(vertexCount, -1) {}

void ClothImpactResponse::refreshMasses(const ClothSolver& s) {
  const std::vector<float>& m = s.model().masses();
  for (int v = 0; v < s.vertexCount(); ++v) inverseMass_[v] = s.isPinned(v) ? 0.0f : 1.0f / m[v];
}

void ClothImpactResponse::beginStep(const std::vector<Vec4f>& x0, std::vector<Vec4f>& x1) {
  stepStart_ = &x0;
  stepEnd_ = &x1;
  ++stepSerial_;
  leftReach_ = false;
  movedThisPass_.clear();
}

int ClothImpactResponse::pass(ClothSolver& s, ClothContactCache& cache, ClothCcdStats& stats,
                              bool onlyMoved) {
  ++passSerial_;  // movedInPass_ holds the serial of the pass that last moved a vertex
  movedLastPass_.swap(movedThisPass_);
  movedThisPass_.clear();
  PassContext ctx{s, cache, stats, passSerial_};
  return narrowPass(ctx, onlyMoved);
}

bool ClothImpactResponse::respond(PassContext& ctx, const int* idx, const float* c,
                                  const Vec3f& normal, int sideHint, bool ordered, int splitAt,
                                  int lowerPart) {
  const std::vector<Vec4f>& X0 = *stepStart_;
  std::vector<Vec4f>& X1 = *stepEnd_;
  const Vec4f n4 = toVec4(normal);
  float d0 = 0.0f, d1 = 0.0f, wsum = 0.0f;
  float w[4];  // inverse masses, the lower layer's scaled in an ordered hit
  for (int k = 0; k < 4; ++k) {
    const bool lower = ordered && (lowerPart == 0 ? k < splitAt : lowerPart == 1 && k >= splitAt);
    w[k] = inverseMass_[idx[k]] * (lower ? params_.lowerLayerWeight : 1.0f);
    d0 += c[k] * X0[idx[k]].dot(n4);
    d1 += c[k] * X1[idx[k]].dot(n4);
    wsum += c[k] * c[k] * w[k];
  }
  if (!(wsum > 0.0f)) return false;
  const float side = sideHint != 0 ? static_cast<float>(sideHint) : (d0 >= 0.0f ? 1.0f : -1.0f);
  const float eta = params_.eta;  // the response's target (detection: eta / hysteresis)
  if (side * d1 >= eta) return false;  // already separated on its side
  const float lambda = (side * eta - d1) / wsum;
  std::vector<Vec4f>& V = ctx.solver.state().v;
  float vn = 0.0f;
  for (int k = 0; k < 4; ++k) {
    const int v = idx[k];
    const float move = c[k] * w[k] * lambda;
    X1[v] += move * n4;
    vn += c[k] * V[v].dot(n4);
    if (move != 0.0f) {
      if (ctx.cache.addCorrection(v, std::abs(move), X1[v])) leftReach_ = true;  // |n| = 1
      if (movedInPass_[v] != ctx.serial) movedInPass_[v] = ctx.serial, movedThisPass_.push_back(v);
    }
  }
  if (side * vn < 0.0f) {  // approaching: inelastic impulse, relative normal velocity 0
    const float mu = vn / wsum;
    for (int k = 0; k < 4; ++k) V[idx[k]] -= (c[k] * w[k] * mu) * n4;
  }
  ++hits_;
  ++ctx.stats.hits;
  return true;
}

template <class Pair>
void ClothImpactResponse::rebaseExactly(Pair& k, float distance, const float* L) const {
  k.baseDistance = distance;
  k.basePath[0] = L[k.vert(0)], k.basePath[1] = L[k.vert(1)];
  k.basePath[2] = L[k.vert(2)], k.basePath[3] = L[k.vert(3)];
  if (distance - params_.eta / params_.hysteresis < kRestingSlack) {
    k.restingUntil = stepSerial_ + kRestingHold;
  }
}

int ClothImpactResponse::filterVt(VertexTrianglePair& k, const float* L, FilterCounts& n) const {
  const std::vector<Vec4f>& X0 = *stepStart_;
  const std::vector<Vec4f>& X1 = *stepEnd_;
  const float eta = params_.eta / params_.hysteresis;  // the detection distance
  // Moved since the base by at most the path lengths since then: still apart?
  const float moved = (L[k.p] - k.basePath[0]) + std::max({L[k.a] - k.basePath[1],
                                                           L[k.b] - k.basePath[2],
                                                           L[k.c] - k.basePath[3]});
  if (k.baseDistance - moved > eta) return kSkip;
  ++n.bound;
  // The cheap tests; each also gives a lower bound of the distance now (x1), to re-base.
  float dNow = k.baseDistance - moved;
  const Vec4f pLo = X0[k.p].cwiseMin(X1[k.p]), pHi = X0[k.p].cwiseMax(X1[k.p]);
  const Vec4f tLo = X0[k.a].cwiseMin(X1[k.a]).cwiseMin(X0[k.b]).cwiseMin(X1[k.b])
                        .cwiseMin(X0[k.c]).cwiseMin(X1[k.c]);
  const Vec4f tHi = X0[k.a].cwiseMax(X1[k.a]).cwiseMax(X0[k.b]).cwiseMax(X1[k.b])
                        .cwiseMax(X0[k.c]).cwiseMax(X1[k.c]);
  float k3 = 0.0f, n11 = 0.0f;
  if (sweptBoxesApart(pLo, pHi, tLo, tHi, eta)) {
    const Vec4f lo = X1[k.a].cwiseMin(X1[k.b]).cwiseMin(X1[k.c]);
    const Vec4f hi = X1[k.a].cwiseMax(X1[k.b]).cwiseMax(X1[k.c]);
    dNow = std::max(dNow, std::sqrt(boxDistanceSquared(X1[k.p], X1[k.p], lo, hi)));
  } else if (noCoplanarity(X0[k.b] - X0[k.a], X0[k.c] - X0[k.a], X0[k.p] - X0[k.a],
                           X1[k.b] - X1[k.a], X1[k.c] - X1[k.a], X1[k.p] - X1[k.a], k3, n11)) {
    if (n11 > 0.0f) dNow = std::max(dNow, std::abs(k3) / n11);  // distance to the plane
    if (dNow <= eta) return kProximityOnly;  // no crossing, but maybe close at the end
  } else {
    return kCubic;  // the cubic decides
  }
  // Re-base on the distance now (the end of this step) and the path lengths now; later
  // corrections add to the path lengths.
  if (stepSerial_ >= k.restingUntil) {
    ++n.rebases;
    rebaseExactly(k, dNow, L);
  }
  return kSkip;
}

int ClothImpactResponse::filterEe(EdgeEdgePair& k, const float* L, FilterCounts& n) const {
  const std::vector<Vec4f>& X0 = *stepStart_;
  const std::vector<Vec4f>& X1 = *stepEnd_;
  const float eta = params_.eta / params_.hysteresis;
  const float moved = std::max(L[k.p] - k.basePath[0], L[k.q] - k.basePath[1]) +
                      std::max(L[k.r] - k.basePath[2], L[k.s] - k.basePath[3]);
  if (k.baseDistance - moved > eta) return kSkip;
  ++n.bound;
  float dNow = k.baseDistance - moved;
  const Vec4f aLo = X0[k.p].cwiseMin(X1[k.p]).cwiseMin(X0[k.q]).cwiseMin(X1[k.q]);
  const Vec4f aHi = X0[k.p].cwiseMax(X1[k.p]).cwiseMax(X0[k.q]).cwiseMax(X1[k.q]);
  const Vec4f bLo = X0[k.r].cwiseMin(X1[k.r]).cwiseMin(X0[k.s]).cwiseMin(X1[k.s]);
  const Vec4f bHi = X0[k.r].cwiseMax(X1[k.r]).cwiseMax(X0[k.s]).cwiseMax(X1[k.s]);
  float k3 = 0.0f, n11 = 0.0f;
  if (sweptBoxesApart(aLo, aHi, bLo, bHi, eta)) {
    dNow = std::max(dNow, std::sqrt(boxDistanceSquared(
                              X1[k.p].cwiseMin(X1[k.q]), X1[k.p].cwiseMax(X1[k.q]),
                              X1[k.r].cwiseMin(X1[k.s]), X1[k.r].cwiseMax(X1[k.s]))));
  } else if (noCoplanarity(X0[k.q] - X0[k.p], X0[k.s] - X0[k.r], X0[k.r] - X0[k.p],
                           X1[k.q] - X1[k.p], X1[k.s] - X1[k.r], X1[k.r] - X1[k.p], k3, n11)) {
    if (n11 > 0.0f) dNow = std::max(dNow, std::abs(k3) / n11);  // distance of the lines
    if (dNow <= eta) return kProximityOnly;
  } else {
    return kCubic;
  }
  if (stepSerial_ >= k.restingUntil) {
    ++n.rebases;
    rebaseExactly(k, dNow, L);
  }
  return kSkip;
}

bool ClothImpactResponse::findContact(const VertexTrianglePair& k, bool mayCross,
                                      Contact& c) const {
  const std::vector<Vec4f>& X0 = *stepStart_;
  const std::vector<Vec4f>& X1 = *stepEnd_;
  const float eta = params_.eta / params_.hysteresis;
  const Vec3f p1 = toVec3(X1[k.p]), a1 = toVec3(X1[k.a]), b1 = toVec3(X1[k.b]), c1 = toVec3(X1[k.c]);
  if (mayCross && vertexTriangleImpact(toVec3(X0[k.p]), toVec3(X0[k.a]), toVec3(X0[k.b]),
                                       toVec3(X0[k.c]), p1, a1, b1, c1, eta, c.hit)) {
    return true;
  }
  // No crossing in the step: a proximity at its end (the point inside the triangle;
  // edges and corners are the edge pairs'), kept on the side it is on.
  Vec3f w;
  const Vec3f q = closestPointOnTriangle(p1, a1, b1, c1, w);
  const Vec3f nrm = (b1 - a1).cross(c1 - a1);
  if (!((q - p1).squaredNorm() < eta * eta && w.minCoeff() > 0.0f && nrm.squaredNorm() > 0.0f)) {
    return false;
  }
  c.hit.t = 1.0;
  c.hit.weights = w;
  c.hit.normal = nrm.normalized();
  c.side = (p1 - q).dot(c.hit.normal) >= 0.0f ? 1 : -1;
  c.proximity = true;
  return true;
}

bool ClothImpactResponse::findContact(const EdgeEdgePair& k, bool mayCross, Contact& c) const {
  const std::vector<Vec4f>& X0 = *stepStart_;
  const std::vector<Vec4f>& X1 = *stepEnd_;
  const float eta = params_.eta / params_.hysteresis;
  const Vec3f p1 = toVec3(X1[k.p]), q1 = toVec3(X1[k.q]), r1 = toVec3(X1[k.r]), s1 = toVec3(X1[k.s]);
  if (mayCross && edgeEdgeImpact(toVec3(X0[k.p]), toVec3(X0[k.q]), toVec3(X0[k.r]),
                                 toVec3(X0[k.s]), p1, q1, r1, s1, eta, c.hit)) {
    return true;
  }
  // A proximity at the step's end: along the closest points, edge 1 to edge 2.
  float a, b;
  if (!(segmentSegmentClosest(p1, q1, r1, s1, a, b) < eta * eta)) return false;
  const Vec3f d = (r1 + b * (s1 - r1)) - (p1 + a * (q1 - p1));
  if (!(d.squaredNorm() > kMinContactDirection2)) return false;
  c.hit.t = 1.0;
  c.hit.weights = Vec3f(a, b, 0.0f);
  c.hit.normal = d.normalized();
  c.side = 1;
  c.proximity = true;
  return true;
}

bool ClothImpactResponse::respondTo(PassContext& ctx, const VertexTrianglePair& k, Contact& c) {
  const ClothLayerTopology& topo = ctx.cache.topology();
  const int lp = topo.layer(k.p), lt = topo.layer(k.a);
  bool ordered = false;
  if (params_.layerOrder && lp != lt) {
    // The triangle's normal is its garment's outward side.
    if (topo.vertexNormal(*stepEnd_, k.p).dot(c.hit.normal) > params_.layerOrderMinCos) {
      c.side = lp > lt ? 1 : -1;
      ordered = true;
    }
  }
  const int idx[4] = {k.p, k.a, k.b, k.c};
  const float cw[4] = {1.0f, -c.hit.weights[0], -c.hit.weights[1], -c.hit.weights[2]};
  // The lower part: the vertex (0) if its layer is below the triangle's, else (1).
  return respond(ctx, idx, cw, c.hit.normal, c.side, ordered, 1, lp < lt ? 0 : 1);
}

bool ClothImpactResponse::respondTo(PassContext& ctx, const EdgeEdgePair& k, Contact& c) {
  const ClothLayerTopology& topo = ctx.cache.topology();
  const int l1 = topo.layer(k.p), l2 = topo.layer(k.r);
  bool ordered = false;
  if (params_.layerOrder && l1 != l2) {
    const Vec3f n1 = topo.edgeNormal(*stepEnd_, k.edge1), n2 = topo.edgeNormal(*stepEnd_, k.edge2);
    if (n1.dot(n2) > params_.layerOrderMinCos) {
      const Vec3f mean = n1 + n2;
      const float align = c.hit.normal.dot(mean) / std::max(mean.norm(), kMinMeanNormal);
      if (std::abs(align) >= kMinLayerAlignment) {
        // The normal points from edge 1 to edge 2; the upper edge goes to the mean
        // normal's side of the lower one.
        const int up = l2 > l1 ? 1 : -1;
        c.side = (align > 0.0f ? 1 : -1) * up;
        ordered = true;
      }
    }
  }
  const float a = c.hit.weights[0], b = c.hit.weights[1];
  const int idx[4] = {k.p, k.q, k.r, k.s};
  const float cw[4] = {-(1.0f - a), -a, 1.0f - b, b};
  return respond(ctx, idx, cw, c.hit.normal, c.side, ordered, 2, l1 < l2 ? 0 : 1);
}

float ClothImpactResponse::distanceNow(const VertexTrianglePair& k) const {
  const std::vector<Vec4f>& X1 = *stepEnd_;
  Vec3f w;
  const Vec3f xp = toVec3(X1[k.p]);
  return (closestPointOnTriangle(xp, toVec3(X1[k.a]), toVec3(X1[k.b]), toVec3(X1[k.c]), w) - xp)
      .norm();
}

float ClothImpactResponse::distanceNow(const EdgeEdgePair& k) const {
  const std::vector<Vec4f>& X1 = *stepEnd_;
  float a, b;
  return std::sqrt(segmentSegmentClosest(toVec3(X1[k.p]), toVec3(X1[k.q]), toVec3(X1[k.r]),
                                         toVec3(X1[k.s]), a, b));
}

template <class Pair>
bool ClothImpactResponse::exactTest(PassContext& ctx, Pair& k, bool mayCross) {
  ++(mayCross ? ctx.stats.narrowTests : ctx.stats.proximityTests);
  bool hit = false;
  Contact c;
  if (findContact(k, mayCross, c)) {
    hit = respondTo(ctx, k, c);
    if (hit && c.proximity) ++ctx.stats.proximityHits;
  }
  ++ctx.stats.rebases;
  rebaseExactly(k, distanceNow(k), ctx.cache.pathLengths().data());
  return hit;
}

int ClothImpactResponse::narrowPass(PassContext& ctx, bool onlyMoved) {
  std::vector<VertexTrianglePair>& vt = ctx.cache.vtPairs();
  std::vector<EdgeEdgePair>& ee = ctx.cache.eePairs();
  const float* L = ctx.cache.pathLengths().data();
  int hitsHere = 0;
  if (!onlyMoved) {
    // Every pair: the filters (read-only but for each pair's own base) run in parallel on
    // fixed chunks; the pairs left for the cubic are then tested and resolved serially in
    // index order (vertex-triangle, then edge-edge): the same for any thread count.
    const int nVt = static_cast<int>(vt.size()), nAll = nVt + static_cast<int>(ee.size());
    const int chunks = (nAll + kFilterChunk - 1) / kFilterChunk;
    if (static_cast<int>(chunkExact_.size()) < chunks) chunkExact_.resize(chunks);
    chunkCounts_.assign(chunks, FilterCounts{});
    auto run = [&](int c) {
      std::vector<int>& out = chunkExact_[c];
      out.clear();
      FilterCounts& n = chunkCounts_[c];
      const int end = std::min(nAll, (c + 1) * kFilterChunk);
      for (int i = c * kFilterChunk; i < end; ++i) {
        const int r = i < nVt ? filterVt(vt[i], L, n) : filterEe(ee[i - nVt], L, n);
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
      ctx.stats.boundTests += chunkCounts_[c].bound;
      ctx.stats.rebases += chunkCounts_[c].rebases;
      for (int code : chunkExact_[c]) {
        const bool mayCross = code >= 0;
        const int i = mayCross ? code : ~code;
        hitsHere += i < nVt ? exactTest(ctx, vt[i], mayCross) : exactTest(ctx, ee[i - nVt], mayCross);
      }
    }
    return hitsHere;
  }
  // The pairs of the vertices moved in the last pass (in the deterministic order of the
  // moves), filtered and tested one by one. A stamp older than this pass's serial is stale
  // (the pair lists may have been rebuilt since): every stamp is below it here.
  const ClothContactCache& cache = ctx.cache;
  if (vtPassStamp_.size() < vt.size()) vtPassStamp_.resize(vt.size(), -1);
  if (eePassStamp_.size() < ee.size()) eePassStamp_.resize(ee.size(), -1);
  queuedVt_.clear();
  queuedEe_.clear();
  for (int v : movedLastPass_) {
    for (int i = cache.vtOfVertexBegin(v); i < cache.vtOfVertexEnd(v); ++i) {
      const int k = cache.vtPairOfVertex(i);
      if (vtPassStamp_[k] != ctx.serial) vtPassStamp_[k] = ctx.serial, queuedVt_.push_back(k);
    }
    for (int i = cache.eeOfVertexBegin(v); i < cache.eeOfVertexEnd(v); ++i) {
      const int k = cache.eePairOfVertex(i);
      if (eePassStamp_[k] != ctx.serial) eePassStamp_[k] = ctx.serial, queuedEe_.push_back(k);
    }
  }
  movedLastPass_.clear();
  FilterCounts n;
  for (int k : queuedVt_) {
    const int r = filterVt(vt[k], L, n);
    if (r != kSkip) hitsHere += exactTest(ctx, vt[k], r == kCubic);
  }
  for (int k : queuedEe_) {
    const int r = filterEe(ee[k], L, n);
    if (r != kSkip) hitsHere += exactTest(ctx, ee[k], r == kCubic);
  }
  ctx.stats.boundTests += n.bound;
  ctx.stats.rebases += n.rebases;
  return hitsHere;
}

}  // namespace simulcap
