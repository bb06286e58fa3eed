#pragma once
/// @file ClothImpactResponse.h
/// @brief The narrow passes of the cloth-cloth CCD over ClothContactCache's pairs, and the
/// response to a hit (Provot 1997 Sec. 4, as an inelastic position / velocity correction).
///
/// A hit: a coplanarity within the detection distance eta_d = eta / hysteresis
/// (vertexTriangleImpact, edgeEdgeImpact of CcdKernels.h, called with eta_d), or, without
/// one, the pair ending the step closer than eta_d (a proximity: the vertex over the
/// triangle's interior, or the two segments' closest points; Provot 1997 Sec. 3.1's
/// proximity test, the repulsion zone of Bridson et al. 2002 Sec. 7.1).
///
/// Response: for a hit with weights c_i (vertex-triangle: 1, -w0, -w1, -w2; edge-edge:
/// -(1 - s), -s, 1 - u, u) along unit normal n (the triangle's, or edge 1 to edge 2), the
/// end-of-step relative normal separation d1 = sum c_i x1_i . n is set to sigma eta:
///
///   x1_i += c_i m_i^-1 (sigma eta - d1) / (sum_j c_j^2 m_j^-1) n,
///
/// and an approaching relative normal velocity v_n = sum c_i v_i . n (sigma v_n < 0) is
/// removed, v_i -= c_i m_i^-1 v_n / (sum_j c_j^2 m_j^-1) n (inelastic impulse; pinned
/// vertices: m^-1 = 0). sigma = sgn(d0), the side the pair came from (d0 at the step's
/// start; a proximity: the side it is on), or, between layers, the layer order
/// (ClothCcdParams::layerOrder; the lower layer's m^-1 scaled by lowerLayerWeight).
/// Separating to eta > eta_d (hysteresis) leaves a resolved pair strictly outside the
/// detection distance: a resting contact is not detected again (and corrected again) in
/// the next steps. Not done: the fail-safe rigid impact zones of Bridson et al. 2002
/// Sec. 7.4 when the passes run out (counted: ClothLayerCollider::unresolvedSteps()).
///
/// A pass: every cached pair through the cheap filters, each a conservative bound
///   1. the base distance - the path lengths since the base > eta_d: skip;
///   2. the swept boxes apart by eta_d (sweptBoxesApart): skip;
///   3. the Bernstein signs of the coplanarity cubic (noCoplanarity): no root, and the
///      distance bound at the step's end, |k3| / |A1 x B1|, above eta_d: skip; no root but
///      closer: the proximity test alone;
/// each re-basing a skipped pair on a lower bound of its distance now. The filters run in
/// parallel over fixed chunks and write only their own pair. The remaining pairs get the
/// cubic and the proximity test and, if hit, the response, serially in index order
/// (vertex-triangle then edge-edge); further passes test the pairs of the vertices moved
/// in the last pass. Results identical for any thread count.

#include <vector>

#include "cloth/CcdKernels.h"
#include "cloth/ClothCcdParams.h"
#include "cloth/ClothContactCache.h"
#include "cloth/ClothState.h"

namespace simulcap {

class ClothSolver;

/// @brief Filters, exact tests and Provot's inelastic response over the cached pairs of one
/// step (see the file comment).
class ClothImpactResponse {
 public:
  ClothImpactResponse() = default;
  ClothImpactResponse(const ClothCcdParams& params, int vertexCount);

  /// @brief Inverse masses from the solver (pinned vertices: 0).
  void refreshMasses(const ClothSolver& s);
  /// @brief A step from @p x0 to @p x1 (corrected in place) begins.
  void beginStep(const std::vector<Vec4f>& x0, std::vector<Vec4f>& x1);
  /// @brief One detection / response pass over @p cache's pairs (@p onlyMoved: only the
  /// pairs of the vertices the previous pass moved); returns the number of hits.
  int pass(ClothSolver& s, ClothContactCache& cache, ClothCcdStats& stats, bool onlyMoved);
  /// @brief Whether a correction since clearLeftReach() moved a vertex out of its reach
  /// (the cache then needs a search).
  bool leftReach() const { return leftReach_; }
  void clearLeftReach() { leftReach_ = false; }
  /// @brief Hits resolved since construction.
  long hits() const { return hits_; }

 private:
  /// What a pass's exact tests and responses work on.
  struct PassContext {
    ClothSolver& solver;
    ClothContactCache& cache;
    ClothCcdStats& stats;
    long serial;  ///< passSerial_ of this pass
  };
  struct FilterCounts {
    long bound = 0, rebases = 0;
  };
  /// Outcomes of the cheap tests.
  enum FilterResult : int {
    kSkip = 0,           ///< apart by more than the detection distance over the step
    kCubic = 1,          ///< may become coplanar: the cubic (and the proximity) decides
    kProximityOnly = 2,  ///< cannot become coplanar (Bernstein signs) but may end close
  };

  int narrowPass(PassContext& ctx, bool onlyMoved);
  /// The cheap tests of a pair (path-length bound, swept boxes, Bernstein signs, the
  /// distance bound at the end; @p L the path lengths); on kSkip re-bases the pair. Writes
  /// nothing but @p k and @p n.
  int filterVt(VertexTrianglePair& k, const float* L, FilterCounts& n) const;
  int filterEe(EdgeEdgePair& k, const float* L, FilterCounts& n) const;
  /// A hit of the exact tests: the impact (or proximity at the step's end) and the side to
  /// separate to along its normal (0: the side at the step's start).
  struct Contact {
    CcdHit hit;
    int side = 0;
    bool proximity = false;
  };
  /// The cubic (if @p mayCross), else the proximity at the step's end, the response, and
  /// an exact re-base (the pair's distance now).
  template <class Pair>
  bool exactTest(PassContext& ctx, Pair& k, bool mayCross);
  /// The impact (cubic, if @p mayCross) or else the proximity of a pair: false if neither.
  bool findContact(const VertexTrianglePair& k, bool mayCross, Contact& c) const;
  bool findContact(const EdgeEdgePair& k, bool mayCross, Contact& c) const;
  /// The layer order's side (ClothCcdParams::layerOrder), then respond().
  bool respondTo(PassContext& ctx, const VertexTrianglePair& k, Contact& c);
  bool respondTo(PassContext& ctx, const EdgeEdgePair& k, Contact& c);
  /// The pair's distance at the step's end.
  float distanceNow(const VertexTrianglePair& k) const;
  float distanceNow(const EdgeEdgePair& k) const;
  /// Provot's correction of a hit on vertices @p idx with weights @p c along @p normal.
  /// @p sideHint: the side (+-1) to separate to along @p normal, 0: the side at the step's
  /// start. @p ordered: a layer-order hit, whose lower primitive's inverse masses are
  /// scaled by lowerLayerWeight: idx [0, splitAt) is the first primitive (vertex or edge 1),
  /// the rest the second, and @p lowerPart says which (0, 1) is the lower layer.
  bool respond(PassContext& ctx, const int* idx, const float* c, const Vec3f& normal,
               int sideHint, bool ordered, int splitAt, int lowerPart);
  /// Re-bases a pair after its exact test: the distance now and the path lengths now.
  template <class Pair>
  void rebaseExactly(Pair& k, float distance, const float* L) const;

  ClothCcdParams params_;
  std::vector<float> inverseMass_;
  const std::vector<Vec4f>* stepStart_ = nullptr;  ///< x0 of the current step
  std::vector<Vec4f>* stepEnd_ = nullptr;          ///< x1, corrected in place
  std::vector<long> movedInPass_;  ///< serial of the pass that last moved a vertex, -1
  std::vector<int> movedThisPass_, movedLastPass_;
  std::vector<long> vtPassStamp_, eePassStamp_;  ///< pass serial that queued a pair
  std::vector<int> queuedVt_, queuedEe_;  ///< a later pass's pairs (of moved vertices)
  std::vector<std::vector<int>> chunkExact_;  ///< per filter chunk: pairs for the exact tests
  std::vector<FilterCounts> chunkCounts_;
  long passSerial_ = 0;
  int stepSerial_ = 0;
  bool leftReach_ = false;
  long hits_ = 0;
};

}  // namespace simulcap
