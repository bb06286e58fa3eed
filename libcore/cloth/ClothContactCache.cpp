#include "cloth/ClothContactCache.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "cloth/BodyCollision.h"
#include "cloth/CcdKernels.h"

namespace simulcap {
namespace {

/// Layers beyond this count skip the distance transform (every vertex counts as near) and
/// share one grid (a grid per layer costs a pass over its cells per query).
constexpr int kMaxTransformLayers = 8;
/// A distance bound that cannot matter (no pair is possible: one layer, no self-collision).
constexpr float kHugeReach = 1.0e9f;
/// Share s of a far vertex's distance bound it may move, r_i = s (D_i - 2 B - eta): below
/// 1/2, so that two far vertices never form a pair, with a margin (see the file comment).
constexpr float kFarReachShare = 0.45f;
/// A vertex that left its reach has its motion reach multiplied by this at the next full
/// search (up to ClothCcdParams::maxReach)...
constexpr float kMotionReachGrowth = 2.0f;
/// ...and every full search of beginFrame multiplies it by this (down to
/// ClothCcdParams::reach): a burst of motion widens the reach for a few frames only.
constexpr float kMotionReachDecay = 0.75f;
/// A reach grown to a motion m within one step is m times this plus kGrownReachSlack (m):
/// the step's motion then lies strictly inside it despite rounding.
constexpr float kGrownReachMargin = 1.01f;
constexpr float kGrownReachSlack = 1e-6f;
/// restingUntil of a pair that a local search removes.
constexpr int kDeadPair = std::numeric_limits<int>::min();

}  // namespace

ClothContactCache::ClothContactCache(ClothLayerTopology topology, const ClothCcdParams& params)
    : params_(params), topology_(std::move(topology)) {
  const int n = topology_.vertexCount();
  const int nT = topology_.triangleCount(), nE = topology_.edgeCount();
  const int layerCount = topology_.layerCount();
  nearMark_.assign(n, 0);
  reference_.assign(n, Vec4f::Zero());
  motionReach_.assign(n, params_.reach);
  reach_.assign(n, 0.0f);
  reachSquared_.assign(n, -1.0f);  // no search yet: the first check fails and searches
  layerDistance_.assign(n, 0.0f);
  grown_.assign(n, 0);
  leftReach_.assign(n, 0);
  vertexInGrid_.assign(n, 0);
  meanWeight_.assign(n, 1.0f);
  pathLength_.assign(n, 0.0f);
  triangleReach_.resize(nT);
  triangleInGrid_.resize(nT);
  triangleGrown_.resize(nT);
  triLo_.resize(nT);
  triHi_.resize(nT);
  edgeReach_.resize(nE);
  edgeInGrid_.resize(nE);
  edgeGrown_.resize(nE);
  edgeLo_.resize(nE);
  edgeHi_.resize(nE);
  visitStamp_.assign(nT + nE, 0);
  vertexVisitStamp_.assign(n, 0);
  fullSearchReference_.assign(n, Vec4f::Zero());
  pathAtReference_.assign(n, 0.0f);
  localVertexMark_.assign(n, 0);
  localTriangleMark_.assign(nT, 0);
  localEdgeMark_.assign(nE, 0);
  gridLayerCount_ = (layerCount >= 1 && layerCount <= kMaxTransformLayers) ? layerCount : 1;
}

void ClothContactCache::markNear(int a, int b) {
  if (++nearSerial_ == std::numeric_limits<int>::max()) {  // the marks start over
    std::fill(nearMark_.begin(), nearMark_.end(), 0);
    nearSerial_ = 1;
  }
  for (int v : {a, b}) {
    if (v < 0) continue;
    nearMark_[v] = nearSerial_;
    for (const int* r = topology_.ringBegin(v); r != topology_.ringEnd(v); ++r) nearMark_[*r] = nearSerial_;
  }
}

void ClothContactCache::countCandidates(ClothCcdStats& stats) const {
  stats.vtCandidates = static_cast<long>(vtPairs_.size());
  stats.eeCandidates = static_cast<long>(eePairs_.size());
  long self = 0;
  if (params_.selfCollision) {
    for (const VertexTrianglePair& k : vtPairs_) self += topology_.layer(k.p) == topology_.layer(k.a);
    for (const EdgeEdgePair& k : eePairs_) self += topology_.layer(k.p) == topology_.layer(k.r);
  }
  stats.selfCandidates = self;
}

void ClothContactCache::rebuildPairLists() {
  // Vertex -> pair lists (the later passes test the pairs of the vertices just moved).
  const int n = static_cast<int>(reference_.size());
  auto csr = [&](std::vector<int>& start, std::vector<int>& list, const auto& pairs) {
    start.assign(n + 1, 0);
    for (const auto& k : pairs) {
      for (int j = 0; j < 4; ++j) ++start[k.vert(j) + 1];
    }
    for (int v = 0; v < n; ++v) start[v + 1] += start[v];
    list.resize(start[n]);
    csrCursor_.assign(start.begin(), start.end() - 1);
    for (int i = 0; i < static_cast<int>(pairs.size()); ++i) {
      for (int j = 0; j < 4; ++j) list[csrCursor_[pairs[i].vert(j)]++] = i;
    }
  };
  csr(vtOfVertexStart_, vtOfVertex_, vtPairs_);
  csr(eeOfVertexStart_, eeOfVertex_, eePairs_);
}

bool ClothContactCache::localSearch(const std::vector<Vec4f>& X0, const std::vector<Vec4f>& X1,
                                    ClothCcdStats& stats) {
  const int n = static_cast<int>(reference_.size());
  const float budget = params_.localBudget;
  const Vec4f& u0 = translationStart_;
  const Vec4f& u1 = translationEnd_;
  localVertices_.clear();
  bool regrid = false;
  for (int v = 0; v < n; ++v) {
    if (!leftReach_[v]) continue;
    // The new reference: the step's start (e = 0 there); it must stay within the budget
    // of the search's, the vertex must be near (in the grids), and this step's motion
    // within its reach (else a full search grows it).
    const Vec4f x = X0[v] - u0;
    const float step = (X1[v] - x - u1).norm();
    // A motion within this very step beyond the reach grows it, up to the largest motion
    // reach of the search (which the grids' contents assume).
    if (!vertexInGrid_[v] || step > largestMotionReach_) return false;
    if ((x - fullSearchReference_[v]).norm() > budget) {
      // Beyond the budget the grids no longer hold its primitives where the queries look.
      // Without distance bounds (every vertex near, its reach its motion reach: no reach
      // assumes the others' references stayed within the budget) the grids are simply
      // rebuilt at the current references; else a full search.
      if (distanceBoundsUsed_) return false;
      regrid = true;
    }
    localVertices_.push_back(v);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const Vec4f du = u1 - u0;
  for (int v : localVertices_) {
    reference_[v] = X0[v] - u0;
    const float step = (X1[v] - reference_[v] - u1).norm();
    if (step > reach_[v]) {
      const float grown = std::min(largestMotionReach_, step * kGrownReachMargin + kGrownReachSlack);
      localReachGrowth_ = std::max(localReachGrowth_, grown - reach_[v]);
      reach_[v] = grown;
      reachSquared_[v] = grown * grown;
    }
    // Path length at the new reference (the step's start).
    pathAtReference_[v] = pathLength_[v] - (X1[v] - X0[v] - du).norm();
    leftReach_[v] = 0;
    localVertexMark_[v] = 1;
  }
  // The primitives that moved, their boxes; their old pairs die.
  localTriangles_.clear();
  localEdges_.clear();
  for (int v : localVertices_) {
    for (int i = topology_.facesBegin(v); i < topology_.facesEnd(v); ++i) {
      const int t = topology_.vertexFace(i);
      if (!localTriangleMark_[t]) localTriangleMark_[t] = 1, localTriangles_.push_back(t);
    }
    for (int i = topology_.edgesBegin(v); i < topology_.edgesEnd(v); ++i) {
      const int e = topology_.vertexEdge(i);
      if (!localEdgeMark_[e]) localEdgeMark_[e] = 1, localEdges_.push_back(e);
    }
    for (int i = vtOfVertexBegin(v); i < vtOfVertexEnd(v); ++i) vtPairs_[vtOfVertex_[i]].restingUntil = kDeadPair;
    for (int i = eeOfVertexBegin(v); i < eeOfVertexEnd(v); ++i) eePairs_[eeOfVertex_[i]].restingUntil = kDeadPair;
  }
  for (int t : localTriangles_) {
    const Vec3i& f = topology_.face(t);
    triangleReach_[t] = std::max({reach_[f[0]], reach_[f[1]], reach_[f[2]]});
    triLo_[t] = reference_[f[0]].cwiseMin(reference_[f[1]]).cwiseMin(reference_[f[2]]);
    triHi_[t] = reference_[f[0]].cwiseMax(reference_[f[1]]).cwiseMax(reference_[f[2]]);
  }
  for (int e : localEdges_) {
    const int a = topology_.edgeVertex(e, 0), b = topology_.edgeVertex(e, 1);
    edgeReach_[e] = std::max(reach_[a], reach_[b]);
    edgeLo_[e] = reference_[a].cwiseMin(reference_[b]);
    edgeHi_[e] = reference_[a].cwiseMax(reference_[b]);
  }
  auto dead = [](const auto& k) { return k.restingUntil == kDeadPair; };
  vtPairs_.erase(std::remove_if(vtPairs_.begin(), vtPairs_.end(), dead), vtPairs_.end());
  eePairs_.erase(std::remove_if(eePairs_.begin(), eePairs_.end(), dead), eePairs_.end());
  if (regrid) {  // the grids at the current references and reaches: the budget starts anew
    buildGrids();
    std::copy(reference_.begin(), reference_.end(), fullSearchReference_.begin());
    localReachGrowth_ = 0.0f;
    ++stats.regrids;
  }
  searchMovedPrimitives();
  rebuildPairLists();
  ++stats.localSearches;
  stats.localVertices += static_cast<long>(localVertices_.size());
  countCandidates(stats);
  stats.searchSeconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return true;
}

long ClothContactCache::verify() const {
  const int n = static_cast<int>(reference_.size());
  const int nT = topology_.triangleCount(), nE = topology_.edgeCount();
  const float eta = params_.eta;
  const std::vector<Vec4f>& X = reference_;
  std::vector<std::pair<int, int>> vt, ee;
  for (const VertexTrianglePair& k : vtPairs_) vt.emplace_back(k.p, k.triangle);
  for (const EdgeEdgePair& k : eePairs_) ee.emplace_back(std::min(k.edge1, k.edge2), std::max(k.edge1, k.edge2));
  std::sort(vt.begin(), vt.end());
  std::sort(ee.begin(), ee.end());
  long missing = 0;
  for (int p = 0; p < n; ++p) {
    const Vec3f xp = toVec3(X[p]);
    for (int t = 0; t < nT; ++t) {
      const Vec3i& f = topology_.face(t);
      if (!pairAllowed(topology_.layer(p), topology_.layer(f[0]))) continue;
      if (topology_.selfNearVt(p, f)) continue;
      const float lim = eta + reach_[p] + std::max({reach_[f[0]], reach_[f[1]], reach_[f[2]]});
      Vec3f w;
      const Vec3f q = closestPointOnTriangle(xp, toVec3(X[f[0]]), toVec3(X[f[1]]), toVec3(X[f[2]]), w);
      if ((q - xp).squaredNorm() > lim * lim) continue;
      if (!std::binary_search(vt.begin(), vt.end(), std::make_pair(p, t))) ++missing;
    }
  }
  for (int e1 = 0; e1 < nE; ++e1) {
    const int p = topology_.edgeVertex(e1, 0), q = topology_.edgeVertex(e1, 1);
    for (int e2 = e1 + 1; e2 < nE; ++e2) {
      const int r = topology_.edgeVertex(e2, 0), u = topology_.edgeVertex(e2, 1);
      if (!pairAllowed(topology_.layer(p), topology_.layer(r))) continue;
      if (topology_.selfNearEe(p, q, r, u)) continue;
      const float lim = eta + std::max(reach_[p], reach_[q]) + std::max(reach_[r], reach_[u]);
      float a, b;
      if (segmentSegmentClosest(toVec3(X[p]), toVec3(X[q]), toVec3(X[r]), toVec3(X[u]), a, b) >
          lim * lim) {
        continue;
      }
      if (!std::binary_search(ee.begin(), ee.end(), std::make_pair(e1, e2))) ++missing;
    }
  }
  return missing;
}

void ClothContactCache::computeDistanceBounds() {
  const int n = static_cast<int>(reference_.size());
  const int nE = topology_.edgeCount(), layerCount = topology_.layerCount();
  float maxEdge = 0.0f;
  for (int i = 0; i < nE; ++i) {
    maxEdge = std::max(maxEdge, (reference_[topology_.edgeVertex(i, 0)] -
                                 reference_[topology_.edgeVertex(i, 1)]).norm());
  }
  if (layerCount < 2 && !params_.selfCollision) {  // nothing can collide
    std::fill(layerDistance_.begin(), layerDistance_.end(), kHugeReach);
    distanceBoundsUsed_ = true;
    return;
  }
  if (params_.selfCollision || layerCount > kMaxTransformLayers || n == 0) {
    std::fill(layerDistance_.begin(), layerDistance_.end(), 0.0f);
    distanceBoundsUsed_ = false;
    return;
  }
  distanceBoundsUsed_ = true;
  // Cells also at least eta + 2 reach (a pair at the smallest reaches spans < 1 cell).
  layerDistanceBounds(topology_, reference_, triLo_, triHi_, maxEdge,
                      params_.eta + 2.0f * params_.reach, layerDistance_, distanceScratch_);
}

void ClothContactCache::fullSearch(const std::vector<Vec4f>& ref, const std::vector<Vec4f>* x1,
                                   const Vec4f& u1, ClothCcdStats& stats) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(reference_.size());
  const int nT = topology_.triangleCount(), nE = topology_.edgeCount();
  const float eta = params_.eta;
  if (visitSerial_ > (1 << 30)) {  // the stamps start over (long before the int overflows)
    visitSerial_ = 0;
    std::fill(visitStamp_.begin(), visitStamp_.end(), 0);
    std::fill(vertexVisitStamp_.begin(), vertexVisitStamp_.end(), 0);
  }
  std::copy(ref.begin(), ref.end(), reference_.begin());
  const std::vector<Vec4f>& X = reference_;
  for (int t = 0; t < nT; ++t) {
    const Vec3i& f = topology_.face(t);
    triLo_[t] = X[f[0]].cwiseMin(X[f[1]]).cwiseMin(X[f[2]]);
    triHi_[t] = X[f[0]].cwiseMax(X[f[1]]).cwiseMax(X[f[2]]);
  }
  for (int i = 0; i < nE; ++i) {
    const int a = topology_.edgeVertex(i, 0), b = topology_.edgeVertex(i, 1);
    edgeLo_[i] = X[a].cwiseMin(X[b]);
    edgeHi_[i] = X[a].cwiseMax(X[b]);
  }
  computeDistanceBounds();
  // Reaches: the adapted motion reach, the distance-bound one for far vertices, and for a
  // vertex that moves farther within this very step, that motion ("grown").
  long grownCount = 0;
  float motionMax = 0.0f;
  for (int v = 0; v < n; ++v) {
    if (leftReach_[v]) motionReach_[v] = std::min(params_.maxReach, kMotionReachGrowth * motionReach_[v]);
    leftReach_[v] = 0;
    // (D - 2 B: the local re-searches may move the reference positions by B.)
    reach_[v] = std::max(motionReach_[v],
                         kFarReachShare * (layerDistance_[v] - 2.0f * params_.localBudget - eta));
    grown_[v] = 0;
    if (x1 != nullptr) {
      const float m = ((*x1)[v] - X[v] - u1).norm();
      if (m > reach_[v]) {
        reach_[v] = m * kGrownReachMargin + kGrownReachSlack;
        grown_[v] = 1;
        ++grownCount;
      }
    }
    if (!grown_[v]) motionMax = std::max(motionMax, motionReach_[v]);
    reachSquared_[v] = reach_[v] * reach_[v];
    pathLength_[v] = 0.0f;
    pathAtReference_[v] = 0.0f;
  }
  std::copy(X.begin(), X.end(), fullSearchReference_.begin());
  // A primitive has pairs only if its distance to the other layers D <= eta + 2 B +
  // max(m + m_max, 1.82 m_max) (see the file comment): the grids hold those within the
  // superset D <= eta + 2 (m + m_max) + 2 B; D >= D_i of each vertex.
  const float budget2 = 2.0f * params_.localBudget;
  largestMotionReach_ = std::max(motionMax, params_.reach);
  localReachGrowth_ = 0.0f;
  auto near = [&](float dl, float rm) { return dl <= eta + 2.0f * (rm + motionMax) + budget2; };
  const std::vector<float>& D = layerDistance_;
  const std::vector<float>& M = motionReach_;
  for (int v = 0; v < n; ++v) vertexInGrid_[v] = !grown_[v] && near(D[v], M[v]);
  for (int t = 0; t < nT; ++t) {
    const Vec3i& f = topology_.face(t);
    triangleReach_[t] = std::max({reach_[f[0]], reach_[f[1]], reach_[f[2]]});
    triangleGrown_[t] = grown_[f[0]] | grown_[f[1]] | grown_[f[2]];
    triangleInGrid_[t] = !triangleGrown_[t] && near(std::max({D[f[0]], D[f[1]], D[f[2]]}),
                                                    std::max({M[f[0]], M[f[1]], M[f[2]]}));
  }
  for (int i = 0; i < nE; ++i) {
    const int a = topology_.edgeVertex(i, 0), b = topology_.edgeVertex(i, 1);
    edgeReach_[i] = std::max(reach_[a], reach_[b]);
    edgeGrown_[i] = grown_[a] | grown_[b];
    edgeInGrid_[i] = !edgeGrown_[i] && near(std::max(D[a], D[b]), std::max(M[a], M[b]));
  }
  vtPairs_.clear();
  eePairs_.clear();
  buildGrids();
  searchGrids();
  if (grownCount > 0) searchGrownPrimitives();
  rebuildPairLists();
  // The common translation is the mean motion of the vertices in pairs (all if none).
  std::fill(meanWeight_.begin(), meanWeight_.end(), 0.0f);
  for (const VertexTrianglePair& k : vtPairs_) {
    meanWeight_[k.p] = meanWeight_[k.a] = meanWeight_[k.b] = meanWeight_[k.c] = 1.0f;
  }
  for (const EdgeEdgePair& k : eePairs_) {
    meanWeight_[k.p] = meanWeight_[k.q] = meanWeight_[k.r] = meanWeight_[k.s] = 1.0f;
  }
  meanCount_ = 0.0f;
  for (float w : meanWeight_) meanCount_ += w;
  if (meanCount_ == 0.0f) {
    std::fill(meanWeight_.begin(), meanWeight_.end(), 1.0f);
    meanCount_ = static_cast<float>(n);
  }
  ++stats.searches;
  countCandidates(stats);
  stats.grownVertices = grownCount;
  stats.searchSeconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void ClothContactCache::searchAtFrameStart(const std::vector<Vec4f>& x, ClothCcdStats& stats) {
  for (float& r : motionReach_) r = std::max(params_.reach, kMotionReachDecay * r);
  fullSearch(x, nullptr, Vec4f::Zero(), stats);
  translationStart_ = Vec4f::Zero();
}

void ClothContactCache::searchAtStepStart(const std::vector<Vec4f>& x0,
                                          const std::vector<Vec4f>& x1, const Vec4f& u1,
                                          ClothCcdStats& stats) {
  fullSearch(x0, &x1, u1, stats);  // u = 0 at the step's start
  translationStart_ = Vec4f::Zero();
  const Vec4f predicted = translationStep_;
  translationStep_ = u1;
  checkReach(x0, x1);  // the path lengths of this step (u1 as the step's motion)
  translationStep_ = predicted;
}

bool ClothContactCache::checkReach(const std::vector<Vec4f>& x0, const std::vector<Vec4f>& x1) {
  const int n = static_cast<int>(reference_.size());
  const Vec4f du = translationStep_, u1 = translationStart_ + translationStep_;
  translationEnd_ = u1;
  bool ok = true;
  Vec4f sum = Vec4f::Zero();
  for (int v = 0; v < n; ++v) {
    // x0 is the last step's end, checked there (this must be the last hook to move x).
    const float m2 = (x1[v] - reference_[v] - u1).squaredNorm();
    const Vec4f d = x1[v] - x0[v];
    pathLength_[v] += (d - du).norm();
    if (m2 > reachSquared_[v]) ok = false, leftReach_[v] = 1;
    sum += meanWeight_[v] * d;
  }
  // The common motion of the next step is predicted from this one's mean.
  translationStep_ = meanCount_ > 0.0f ? Vec4f(sum / meanCount_) : Vec4f::Zero();
  return ok;
}

}  // namespace simulcap
