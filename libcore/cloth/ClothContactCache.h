#pragma once
/// @file ClothContactCache.h
/// @brief The candidate pairs of the cloth-cloth CCD, kept across steps and frames
/// (Bridson et al. 2002 Sec. 6.4's proximity culling, kept over time), so that a step tests
/// only the pairs that can touch.
///
/// Every vertex has a reference position X_i and a reach r_i, and the cache holds every
/// pair (P, Q) (vertex-triangle, edge-edge) with
///
///   d_X(P, Q) <= eta + r_P + r_Q       (r_P = max r_i over P's vertices),
///
/// d_X the distance with every vertex at its X. In every step each vertex is checked at the
/// step's end, |x_i - X_i - u| <= r_i, u a translation common to all vertices (the mean
/// motion of the vertices in pairs, predicted from the previous step, linear in the step).
/// Then at any time of the step any pair's points moved relative to each other by at most
/// r_P + r_Q (u cancels), so a pair outside the cache stays farther than eta apart: only
/// cached pairs can touch, and the cubic test of those is exact.
///
/// Full search (beginFrame every ClothCcdParams::framesPerSearch frames, or at a step's
/// start when a local search cannot repair the cache): X = the positions;
///
///   r_i = max(m_i, s (D_i - 2 B - eta)),   s = kFarReachShare = 0.45,
///
/// m_i the vertex's motion reach, D_i a lower bound of the distance from its one-ring to the
/// other layers (LayerDistanceBounds.h) and B = localBudget (local searches may move two
/// references by B each), so that vertices far from any other garment (trouser legs,
/// sleeves) may move far. As s < 1/2, two far vertices can never form a pair; a far vertex
/// and one of motion reach m <= m_max only if D - 2 B - eta <= m_max / (1 - s) = 1.82 m_max.
/// So only primitives with D <= eta + 2 B + 2 (m + m_max) (a superset of both cases) enter
/// the uniform grids (per layer, items inflated by their reach), which pair them. The
/// motion reach starts at ClothCcdParams::reach, doubles for a vertex that left it (up to
/// maxReach) and decays by 3/4 per full search of beginFrame. With self-collision there is
/// no such bound (a vertex's own layer is always near: D_i = 0, r_i = m_i, every primitive
/// in the grids).
///
/// Local search (a step where vertices left their reach, as BodyCollider re-searches a
/// vertex): those vertices get X_i = their position at the step's start (less u), their
/// pairs are dropped and their primitives searched again in the grids (queries grown by B);
/// allowed while every X_i stays within B of its full search (without the distance bound:
/// the grids are rebuilt at the current X instead, and B counts from there), the vertex was
/// near, and its motion in this step fits the largest motion reach. Otherwise, and for a
/// vertex that moves more than its reach within one step (its reach grows to that motion
/// and its pairs are searched against every primitive: rare, e.g. 300 m/s), a full search
/// at the step's start. verify() checks the invariant by brute force.
///
/// Each pair carries a base: a lower bound of its distance and its vertices' path lengths
/// L_i (sum of |step motion - u's|, plus the corrections) when it was measured; its distance
/// now is at least base distance - the path lengths since (ClothImpactResponse's first
/// filter). Flat arrays kept between frames (no allocation once warm).

#include <cstdint>
#include <vector>

#include "cloth/ClothCcdParams.h"
#include "cloth/ClothLayerTopology.h"
#include "cloth/ClothState.h"
#include "cloth/UniformGrid.h"
#include "cloth/LayerDistanceBounds.h"

namespace simulcap {

/// @brief A cached vertex-triangle pair and its base (the search, or the step where it was
/// last re-based).
struct VertexTrianglePair {
  int p, a, b, c;         ///< vertex, triangle corners (counter-clockwise)
  float baseDistance;     ///< a lower bound of the pair's distance at the base
  float basePath[4];      ///< path lengths L of p, a, b, c at the base
  int triangle;
  int restingUntil;       ///< no re-base before this step serial (a resting contact)
  int vert(int j) const { return j == 0 ? p : j == 1 ? a : j == 2 ? b : c; }
};

/// @brief A cached edge-edge pair, edges (p, q) and (r, s), and its base.
struct EdgeEdgePair {
  int p, q, r, s;
  float baseDistance;
  float basePath[4];      ///< path lengths L of p, q, r, s at the base
  int edge1, edge2;
  int restingUntil;
  int vert(int j) const { return j == 0 ? p : j == 1 ? q : j == 2 ? r : s; }
};

/// @brief Reference positions, reaches and candidate pairs of a layered cloth mesh, with the
/// full and local searches that keep the invariant above (see the file comment).
class ClothContactCache {
 public:
  ClothContactCache() = default;
  ClothContactCache(ClothLayerTopology topology, const ClothCcdParams& params);

  const ClothLayerTopology& topology() const { return topology_; }
  /// @brief Whether pairs between these layers are tested (different, or self-collision).
  bool pairAllowed(int layerA, int layerB) const {
    return layerA != layerB || params_.selfCollision;
  }

  /// @brief beginFrame's full search: the motion reaches decay (by kMotionReachDecay, not
  /// below ClothCcdParams::reach), then a search at @p x with u = 0.
  void searchAtFrameStart(const std::vector<Vec4f>& x, ClothCcdStats& stats);
  /// @brief A full search at the step's start @p x0 whose reaches cover the motion to
  /// @p x1 (common translation @p u1 over the step), and this step's path lengths.
  void searchAtStepStart(const std::vector<Vec4f>& x0, const std::vector<Vec4f>& x1,
                         const Vec4f& u1, ClothCcdStats& stats);
  /// @brief Re-references the vertices that left their reach at the step's start @p x0
  /// and searches their primitives' pairs again; false if a full search is needed instead.
  bool localSearch(const std::vector<Vec4f>& x0, const std::vector<Vec4f>& x1,
                   ClothCcdStats& stats);
  /// @brief The per-step reach check and path lengths of the step @p x0 -> @p x1 (x0 the
  /// last step's end, checked there); predicts the next step's common motion. False if a
  /// vertex left its reach (marked for localSearch).
  bool checkReach(const std::vector<Vec4f>& x0, const std::vector<Vec4f>& x1);
  /// @brief The step ends: u at its end is the next one's start; @p meanStepMotion (this
  /// step's mean motion, meanStepMotion() after checkReach) predicts the next step's.
  void endStep(const Vec4f& meanStepMotion) {
    translationStart_ = translationEnd_;
    translationStep_ = meanStepMotion;
  }
  /// @brief The predicted change of u over the next step (after checkReach: this step's
  /// mean motion).
  const Vec4f& meanStepMotion() const { return translationStep_; }
  /// @brief u's change over the current step.
  Vec4f translationChange() const { return translationEnd_ - translationStart_; }

  /// @brief A correction moved vertex @p v by @p distance to @p x1 at the step's end:
  /// its path length grows by that; returns whether it left its reach (then marked).
  bool addCorrection(int v, float distance, const Vec4f& x1) {
    pathLength_[v] += distance;
    if ((x1 - reference_[v] - translationEnd_).squaredNorm() > reachSquared_[v]) {
      leftReach_[v] = 1;
      return true;
    }
    return false;
  }

  std::vector<VertexTrianglePair>& vtPairs() { return vtPairs_; }
  std::vector<EdgeEdgePair>& eePairs() { return eePairs_; }
  /// @brief Vertex -> pairs: the pairs of vertex @p v are vtPairOfVertex(i) for i in
  /// [vtOfVertexBegin(v), vtOfVertexEnd(v)) (likewise edge-edge).
  int vtOfVertexBegin(int v) const { return vtOfVertexStart_[v]; }
  int vtOfVertexEnd(int v) const { return vtOfVertexStart_[v + 1]; }
  int vtPairOfVertex(int i) const { return vtOfVertex_[i]; }
  int eeOfVertexBegin(int v) const { return eeOfVertexStart_[v]; }
  int eeOfVertexEnd(int v) const { return eeOfVertexStart_[v + 1]; }
  int eePairOfVertex(int i) const { return eeOfVertex_[i]; }
  /// @brief L_i: each vertex's path relative to the common translation since the search.
  const std::vector<float>& pathLengths() const { return pathLength_; }
  /// @brief The reach r_i of vertex @p v.
  float reach(int v) const { return reach_[v]; }

  /// @brief Checks the invariant by brute force (tests; O(primitives^2)): the number of
  /// pairs that meet d <= eta + r_P + r_Q in the reference configuration but are not
  /// cached (0 when correct).
  long verify() const;

 private:
  /// Items (triangles, edges or vertices) in a uniform grid, one cell list per layer (CSR
  /// over layer * cells + cell).
  /// Per bucket (layer group x cell) the items whose inflated boxes meet it (UniformGrid.h).
  using LayerGrid = BucketLists<int>;

  void fullSearch(const std::vector<Vec4f>& ref, const std::vector<Vec4f>* x1, const Vec4f& u1,
                  ClothCcdStats& stats);
  void computeDistanceBounds();
  void buildGrids();
  void fillGrid(LayerGrid& g, bool triangles);
  void fillVertexGrid();
  /// Fills @p g with items 0 .. count - 1: @p cellsOf(item, c) writes an item's cell range
  /// to c and returns its layer's first bucket, or -1 to leave it out.
  template <class CellsOf>
  void fillLayerGrid(LayerGrid& g, int count, CellsOf&& cellsOf);
  void searchGrids();
  void searchGrownPrimitives();
  void searchMovedPrimitives();
  void rebuildPairLists();
  void countCandidates(ClothCcdStats& stats) const;
  /// The cache's criterion for vertex @p p and triangle @p t at the references (layers,
  /// boxes, topological distance, then the distance): true and @p d if cached.
  bool vtWithinReach(int p, int t, float& d) const;
  bool eeWithinReach(int e1, int e2, float& d) const;
  void addVt(int p, int t, float d);
  void addEe(int e1, int e2, float d);
  /// Marks @p a and @p b (if >= 0) and the vertices within selfRings - 1 edges of them
  /// (the searches' O(1) form of topologicallyNear, one query at a time).
  void markNear(int a, int b);
  bool nearMarked(int v) const { return nearMark_[v] == nearSerial_; }
  int gridLayerOf(int layer) const { return gridLayerCount_ == 1 ? 0 : layer; }
  bool cellRange(const Vec4f& lo, const Vec4f& hi, float pad, int* c) const {
    return grid_.cellRange(lo, hi, pad, c);
  }

  ClothCcdParams params_;
  ClothLayerTopology topology_;
  int gridLayerCount_ = 1;  ///< one grid per layer (up to kMaxTransformLayers), else one

  // The cache: reference positions, reaches, pairs.
  std::vector<Vec4f> reference_;     ///< X_i
  std::vector<float> motionReach_;   ///< m_i, adapted (doubled on a violation)
  std::vector<float> reach_, reachSquared_;   ///< r_i, r_i^2
  std::vector<float> triangleReach_, edgeReach_;  ///< r_P: max over the corners
  std::vector<float> layerDistance_;  ///< D_i: lower bound of the one-ring's distance to other layers
  std::vector<char> grown_;          ///< reach grown to this step's motion (searched against all)
  std::vector<char> leftReach_;      ///< left its reach (local search pending)
  std::vector<char> vertexInGrid_, triangleInGrid_, edgeInGrid_;  ///< near: in the grids
  std::vector<char> triangleGrown_, edgeGrown_;
  std::vector<float> meanWeight_;    ///< 1 for the vertices in pairs (u is their mean motion)
  float meanCount_ = 0.0f;
  std::vector<VertexTrianglePair> vtPairs_;
  std::vector<EdgeEdgePair> eePairs_;
  std::vector<int> vtOfVertexStart_, vtOfVertex_, eeOfVertexStart_, eeOfVertex_;  ///< CSR
  std::vector<int> csrCursor_;
  // The common translation u.
  Vec4f translationStart_ = Vec4f::Zero();  ///< at the last step's end
  Vec4f translationStep_ = Vec4f::Zero();   ///< its predicted change over the next step
  Vec4f translationEnd_ = Vec4f::Zero();    ///< at the current step's end
  std::vector<float> pathLength_;       ///< L_i: path relative to the common translation
  std::vector<float> pathAtReference_;  ///< L_i at each vertex's reference (0 at the search)
  std::vector<Vec4f> fullSearchReference_;  ///< X at the last full search (or regrid)
  float largestMotionReach_ = 0.0f;  ///< m_max of the last full search
  float localReachGrowth_ = 0.0f;    ///< the most a local search grew a reach since then
  bool distanceBoundsUsed_ = true;   ///< reaches from D_i (false: every vertex near)

  // Scratch of the searches (capacity kept).
  LayerDistanceScratch distanceScratch_;
  std::vector<Vec4f> triLo_, triHi_, edgeLo_, edgeHi_;  ///< boxes at the references
  LayerGrid triangleGrid_, edgeGrid_, vertexGrid_;
  GridFrame grid_;
  int gridCells_ = 1;  ///< grid_.cellCount(): one layer group's buckets
  std::vector<int> visitStamp_, vertexVisitStamp_;  ///< a query's visited items
  int visitSerial_ = 0;
  std::vector<int> nearMark_;  ///< markNear's marks (nearSerial_ = marked)
  int nearSerial_ = 0;
  std::vector<int> localVertices_, localTriangles_, localEdges_;  ///< a local search's
  std::vector<char> localVertexMark_, localTriangleMark_, localEdgeMark_;
};

}  // namespace simulcap
