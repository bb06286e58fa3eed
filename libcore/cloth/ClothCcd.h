#pragma once
/// @file ClothCcd.h
/// @brief Continuous collision detection kernels for cloth-cloth contact (Provot 1997,
/// "Collision and self-collision handling in cloth model dedicated to design garments",
/// Sec. 3.2; robust form of Bridson, Fedkiw and Anderson 2002, "Robust treatment of
/// collisions, contact and friction for cloth animation", Sec. 6.4).
///
/// Over one step every vertex moves on a straight line, x(t) = x^0 + t (x^1 - x^0),
/// t in [0, 1]. Four points become coplanar when
///
///   f(t) = ((x1(t) - x0(t)) x (x2(t) - x0(t))) . (x3(t) - x0(t)) = 0,
///
/// a cubic in t (vertex-triangle: x0, x1, x2 the triangle and x3 the vertex; edge-edge:
/// edges (x0, x1) and (x2, x3), written as (x1 - x0) x (x3 - x2) . (x2 - x0)). The
/// kernels find the roots in [0, 1] in increasing order (split at the cubic's critical
/// points, bisection on each monotone piece, in double precision), and at each root test
/// whether the primitives are actually within @p eta of each other (the point inside the
/// triangle, or the closest points of the two segments): the first such root is the time
/// of impact. A discrete test at t = 1 misses a vertex that crossed a triangle within the
/// step; this one does not.
///
/// ClothLayerCollider runs them as a ClothHooks between garments (layers) and within them
/// (self-collision): see its comment. A hit: a coplanarity within the detection distance
/// eta_d = eta / hysteresis (the kernels above, called with eta_d), or, without one, the
/// pair ending the step closer than eta_d (a proximity: the vertex over the triangle's
/// interior, or the two segments' closest points; Provot 1997 Sec. 3.1's proximity test,
/// the repulsion zone of Bridson et al. 2002 Sec. 7.1). Response (Provot 1997 Sec. 4, as an
/// inelastic position/velocity correction): for a hit with weights c_i (vertex-triangle:
/// 1, -w0, -w1, -w2; edge-edge: -(1 - s), -s, 1 - u, u) along normal n (the triangle's, or
/// edge 1 to edge 2), the end-of-step relative normal separation d1 = sum c_i x1_i . n is
/// set to sigma eta, x1_i += c_i m_i^-1 (sigma eta - d1) / (sum_j c_j^2 m_j^-1) n, and an
/// approaching relative normal velocity is removed (inelastic impulse; pinned vertices:
/// m^-1 = 0). sigma = sgn(d0), the side the pair came from (d0 at the step's start; a
/// proximity: the side it is on), or, between layers, the layer order
/// (ClothCcdParams::layerOrder). Separating to eta > eta_d (hysteresis) leaves a resolved
/// pair strictly outside the detection distance: a resting contact is not detected again
/// (and corrected again) in the next steps. Not done: the fail-safe rigid impact zones of
/// Bridson et al. 2002 Sec. 7.4 when the passes run out (counted: unresolvedSteps()).

#include <cstdint>
#include <vector>

#include "cloth/ClothState.h"
#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief A time of impact: t in [0, 1] within the step, and the contact's weights
/// (vertex-triangle: barycentric coordinates of the point on the triangle; edge-edge:
/// (s, u, 0), the points x0 + s (x1 - x0) and x2 + u (x3 - x2)), and the contact normal
/// at t (triangle normal, or the direction between the two closest edge points).
struct CcdHit {
  double t = 1.0;
  Vec3f weights = Vec3f::Zero();
  Vec3f normal = Vec3f::Zero();
};

/// @brief Roots of c0 + c1 t + c2 t^2 + c3 t^3 in [0, 1], increasing, written to
/// @p roots (at most 3); returns the count. Exact zero intervals (all coefficients 0)
/// report t = 0.
int cubicRootsInUnitInterval(double c0, double c1, double c2, double c3, double roots[3]);

/// @brief Earliest time at which vertex p (p0 -> p1) comes within @p eta of triangle
/// (a, b, c) (a0 -> a1, ...) through a coplanarity of the four points; false if none.
bool vertexTriangleImpact(const Vec3f& p0, const Vec3f& a0, const Vec3f& b0, const Vec3f& c0,
                          const Vec3f& p1, const Vec3f& a1, const Vec3f& b1, const Vec3f& c1,
                          float eta, CcdHit& hit);

/// @brief Earliest time at which edge (x0, x1) comes within @p eta of edge (x2, x3)
/// through a coplanarity of the four points; false if none.
bool edgeEdgeImpact(const Vec3f& x00, const Vec3f& x10, const Vec3f& x20, const Vec3f& x30,
                    const Vec3f& x01, const Vec3f& x11, const Vec3f& x21, const Vec3f& x31,
                    float eta, CcdHit& hit);

/// @brief Closest points of segments (p, q) and (r, s): parameters @p a on the first and
/// @p b on the second, both clamped to [0, 1] (Ericson 2005, Sec. 5.1.9); returns the
/// squared distance.
float segmentSegmentClosest(const Vec3f& p, const Vec3f& q, const Vec3f& r, const Vec3f& s,
                            float& a, float& b);


class ClothSolver;
class ClothModel;
class Config;

/// @brief Constants of the cloth-cloth collision.
struct ClothCcdParams {
  /// The separation a hit is resolved to (the response's target), m: layers in contact
  /// rest between eta / hysteresis and eta apart.
  float eta = 0.002f;
  /// Hysteresis of the response (>= 1): pairs are detected within the detection distance
  /// eta / hysteresis (the impact kernels' and the filters' threshold, and the proximity
  /// test's) and separated to eta, so that a resolved pair ends strictly outside the
  /// detection distance, by (1 - 1 / hysteresis) eta (0.67 mm at the defaults), and the
  /// filters skip it in the next steps until it has moved that far again. 1: detection at
  /// eta, every resting pair sits on the threshold and is detected, tested exactly and
  /// corrected again every step (4x the exact tests and 13x the corrections in
  /// test_cloth_ccd_self's resting stack, most steps unresolved).
  float hysteresis = 1.5f;
  int maxPasses = 4;   ///< detection/response passes per step
  /// Motion a vertex near another layer may make, relative to the common translation of
  /// the cloth, before it is searched again (m): pairs closer than eta + 2 reach are cached
  /// (more for far or fast vertices, see the class comment).
  float reach = 0.005f;
  /// Largest motion reach: a vertex that leaves its reach has it doubled (up to this) at
  /// the next full search; it decays by 3/4 per full search towards `reach`.
  float maxReach = 0.02f;
  /// How far a vertex's reference position may move by local re-searches (only its own
  /// pairs searched again, as BodyCollider re-searches a vertex) before a full search, m.
  float localBudget = 0.01f;
  /// beginFrame searches in full every this many frames (and whenever the positions were
  /// changed between frames); in between the cache carries over, kept valid per step.
  int framesPerSearch = 4;
  /// Also pairs within one layer (self-collision: a sleeve against the shirt's side, one
  /// trouser leg against the other), between primitives at least selfRings edges apart in
  /// the mesh graph: a vertex and a triangle whose three corners are each >= selfRings
  /// edges from the vertex, two edges whose endpoints are pairwise >= selfRings edges
  /// apart (nearer primitives are neighbours on the surface, kept apart by its springs,
  /// and touch at rest). The same cache, filters and response as between layers, but no
  /// layer order: a pair within a layer is separated on the side it came from. The other
  /// layers' distance bound then no longer holds (the own layer is always near): every
  /// vertex is "near", its reach the motion reach. Costly where garments move fast
  /// relative to each other's mean (walking limbs leave their reaches about once a frame,
  /// and a pinched armpit keeps the response busy): bench_cloth_ccd's walk, 2-core EPYC,
  /// 1 thread: collider 17 ms per frame without, 470 ms with (the figures in
  /// bench_cloth_ccd.cpp's comment); cheap on slow or resting cloth.
  bool selfCollision = true;
  /// Topological distance (edges) from which pairs within a layer are tested (>= 1; 1:
  /// only primitives sharing a vertex are skipped; 3: a vertex's two-ring is skipped).
  int selfRings = 3;
  /// Higher layer ids lie outside lower ones: where a hit pairs two layers whose surfaces
  /// are stacked (normals n_A . n_B > layerOrderMinCos), the upper one is put on the
  /// outside (the normal side) of the lower one, whichever side it came from (this also
  /// repairs an inversion that comes into contact); elsewhere (opposed surfaces, e.g. a
  /// sleeve against the hip) the pair stays on the side it came from.
  bool layerOrder = false;
  float layerOrderMinCos = 0.0f;
  /// With the layer order: the lower primitive's inverse masses are scaled by this in the
  /// response (1: plain mass weighting; 0: only the upper garment moves, as where the body
  /// holds the lower one, so that the body and the layers do not push a vertex back and
  /// forth).
  float lowerLayerWeight = 1.0f;

  /// @brief Reads "cloth.ccd" (configs/default.jsonc); out-of-range values throw
  /// UsageError naming the key.
  static ClothCcdParams fromConfig(const Config& config);
};

/// @brief Diagnostics of ClothLayerCollider (this frame: since the last beginFrame).
struct ClothCcdStats {
  long searches = 0;        ///< candidate searches (1 in beginFrame + re-searches)
  long vtCandidates = 0;    ///< vertex-triangle pairs cached by the last search
  long eeCandidates = 0;    ///< edge-edge pairs cached by the last search
  long selfCandidates = 0;  ///< of those, pairs within one layer (self-collision)
  long correctionSearches = 0;  ///< searches because a correction left a vertex's reach
  long localSearches = 0;   ///< local re-searches (steps where vertices left their reach)
  long localVertices = 0;   ///< vertices searched again locally
  long regrids = 0;         ///< local searches that rebuilt the grids (see localSearch)
  long grownVertices = 0;   ///< vertices whose reach the last search grew (fast motion)
  long boundTests = 0;      ///< candidates past the distance bound (box, Bernstein tests)
  long rebases = 0;         ///< candidates whose distance was measured again
  long narrowTests = 0;     ///< candidates that passed the cheap filters (cubic solved)
  long proximityTests = 0;  ///< candidates only tested for proximity (cannot cross: no cubic)
  long hits = 0;            ///< corrections applied
  long proximityHits = 0;   ///< hits by proximity at the step's end (no crossing in it)
  long unresolvedSteps = 0; ///< steps whose last pass still corrected something
  double searchSeconds = 0.0;  ///< wall time in the searches
  double checkSeconds = 0.0;   ///< wall time in the per-step reach checks
  double narrowSeconds = 0.0;  ///< wall time in the per-step passes
};

/// @brief Continuous collision between garments (layers) as a ClothHooks: vertex-triangle
/// and edge-edge pairs of different layers, and within a layer between primitives at least
/// ClothCcdParams::selfRings edges apart (self-collision; Provot 1997; the kernels above),
/// from a cache of candidate pairs kept across steps and frames, so that a step tests only
/// the pairs that can touch.
///
/// Use: ClothHookPair<BodyCollider, ClothLayerCollider>: it must be the last hook that
/// moves vertices in afterStep (each step is assumed to start where its afterStep left
/// the vertices; changes between frames are noticed and searched afresh). Layers: an id
/// per vertex (e.g. the garment index; a face's vertices share a layer), or the model's
/// connected components. Pairs within one layer only with ClothCcdParams::selfCollision
/// (the default), and there without a preferred side.
///
/// The cache (Bridson et al. 2002 Sec. 6.4's proximity culling, kept over time): every
/// vertex has a reference position X_i and a reach r_i, and the cache holds every pair
/// (P, Q) (vertex-triangle, edge-edge) with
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
/// Searches. Full (beginFrame, every ClothCcdParams::framesPerSearch frames): X = the
/// positions; r_i = max(motion reach, 0.45 (D_i - 2 B - eta)) with D_i a lower bound of the
/// distance from vertex i's one-ring to the other layers (a coarse Chebyshev distance
/// transform of the layers' triangle boxes and vertices, bit-parallel dilations, cells
/// >= the longest edge: D_i = (k - 2) cells at k cells) and B = localBudget, so that
/// vertices far from any other garment (trouser legs, sleeves) may move far. The motion
/// reach starts at ClothCcdParams::reach, doubles for a vertex that left it (up to
/// maxReach) and decays by 3/4 per full search. With these reaches a cached pair has
/// d <= eta + 1.82 (its motion reaches + the largest), so only primitives with D below
/// that (+ 2 B) enter a uniform grid (per layer, items inflated by their reach), which
/// pairs them. With self-collision there is no such bound (a vertex's own layer is always
/// near: D_i = 0, r_i = the motion reach, every primitive in the grids). Local (a step
/// where vertices left their reach, as BodyCollider re-searches a vertex): those vertices
/// get X_i = their position at the step's start (less u), their pairs are dropped and
/// their primitives searched again in the grid (queries grown by B); allowed while every
/// X_i stays within B of its full search (without the distance bound: the grids are rebuilt
/// at the current X instead, and B counts from there), the vertex was near, and its motion
/// in this step fits the largest motion reach. Otherwise,
/// and for a vertex that moves more than its reach within one step (its reach grows to
/// that motion and its pairs are searched against every primitive: rare, e.g. 300 m/s), a
/// full search at the step's start. verifyCache() checks the invariant by brute force.
///
/// A step: the reach check and the path lengths L_i (sum of |step motion - u's|, plus the
/// corrections) over all vertices; then every cached pair: a bound (its distance at its
/// base - the path lengths since then > eta_d: skip), the swept boxes (apart by eta_d:
/// skip), the Bernstein signs of the coplanarity cubic (no root and the distance bound at
/// the step's end, |k3| / |A1 x B1|, above eta_d: skip; no root but closer: the proximity
/// test alone), each re-basing the pair on a lower bound of its distance now; these
/// filters run in parallel over fixed chunks and only read shared data. The remaining
/// pairs get the cubic and the proximity test and, if hit, the response, serially in index
/// order (vertex-triangle then edge-edge); further passes test the pairs of the vertices
/// moved in the last pass. A correction that takes a vertex out of its
/// reach triggers a local search. Flat arrays kept between frames (no allocation once
/// warm); results identical for any thread count.
class ClothLayerCollider {
 public:
  /// @brief Layers = connected components of the model's faces, numbered in the order of
  /// their lowest vertex (an isolated vertex is its own layer).
  explicit ClothLayerCollider(const ClothSolver& s, ClothCcdParams params = {});
  /// @brief Layer of every vertex given (size vertexCount(); a face's three vertices must
  /// share a layer): std::invalid_argument otherwise.
  ClothLayerCollider(const ClothSolver& s, std::vector<int> layerOfVertex,
                     ClothCcdParams params = {});

  /// @brief Connected components of @p model's faces (see the first constructor).
  static std::vector<int> componentLayers(const ClothModel& model);

  /// @brief Static repair of layer inversions, e.g. after dressing garments that were made
  /// (or skinned) independently: every vertex whose closest triangle of another layer
  /// within @p depth has stacked normals (as ClothCcdParams::layerOrder) and a closest
  /// point off that garment's border is put on its side of the layer order at eta: an upper
  /// vertex on the wrong (inner) side is moved out along the triangle's (pseudo-)normal; a
  /// lower vertex on the outer side of an upper triangle moves the triangle out instead
  /// (nothing is pushed towards the body). Repeated up to @p iterations times while
  /// anything moved; velocities are kept. Returns the number of moves. A teleport, not a
  /// simulated motion: use it before simulating (the CCD of the next steps keeps the order).
  int resolveInversions(ClothSolver& s, float depth = 0.03f, int iterations = 8);

  /// @brief Searches the candidate pairs at the current positions (in full every
  /// framesPerSearch frames or after outside changes to the positions; else the cache,
  /// checked every step, carries over).
  void beginFrame(ClothSolver& s);
  /// @brief Nothing.
  void beforeStep(ClothSolver&, int) {}
  /// @brief Detects and resolves crossings between previousPositions() and state().x.
  void afterStep(ClothSolver& s, int step);
  /// @brief Remembers the positions (to notice changes made between frames).
  void endFrame(ClothSolver& s);

  /// @brief The constants.
  const ClothCcdParams& params() const { return params_; }
  /// @brief The distance within which a pair is a hit: eta / hysteresis.
  float detectionDistance() const { return params_.eta / params_.hysteresis; }
  /// @brief The layer of each vertex.
  const std::vector<int>& layers() const { return layer_; }
  /// @brief Hits resolved since construction (diagnostics).
  long hits() const { return hits_; }
  /// @brief Steps that ended with a hit still unresolved after maxPasses.
  long unresolvedSteps() const { return unresolved_; }
  /// @brief Candidate searches since construction.
  long searches() const { return searches_; }
  /// @brief Counters of the current (or last) frame.
  const ClothCcdStats& frameStats() const { return frame_; }
  /// @brief The reach of vertex @p v (as the cache uses it now).
  float reachOf(int v) const { return reach_[v]; }
  /// @brief Checks the cache's invariant by brute force (tests; O(primitives^2)): the
  /// number of pairs that meet the criterion d <= eta + r_P + r_Q in the reference
  /// configuration but are not cached (0 when correct).
  long verifyCache() const;

 private:
  /// A cached pair, with the distance and the vertices' path lengths (L_) at its base
  /// (the search, or the step where it was last re-based).
  struct VtPair {
    int p, a, b, c;  ///< vertex, triangle corners (counter-clockwise)
    float d;         ///< distance at the base
    float lb[4];     ///< L_ of p, a, b, c at the base
    int tri;
    int holdUntil;   ///< no re-base before this step serial (a resting contact)
    int vert(int j) const { return j == 0 ? p : j == 1 ? a : j == 2 ? b : c; }
  };
  struct EePair {
    int p, q, r, s;  ///< edge (p, q), edge (r, s)
    float d;
    float lb[4];
    int e1, e2;
    int holdUntil;
    int vert(int j) const { return j == 0 ? p : j == 1 ? q : j == 2 ? r : s; }
  };
  /// Items (triangles or edges) in a uniform grid, one cell list per layer (CSR over
  /// layer * cells + cell).
  struct LayerGrid {
    std::vector<int> start, items, cursor;
  };

  void refreshMasses(const ClothSolver& s);
  void search(const std::vector<Vec4f>& ref, const std::vector<Vec4f>* x1, const Vec4f& u1);
  void computeDistanceBounds();
  void buildGrids();
  void fillGrid(LayerGrid& g, bool triangles);
  void nearSearch();
  void fillVertexGrid();
  void rebuildPairLists();
  /// The candidate counters of frame_ (after a search).
  void countCandidates();
  /// Re-references the vertices that left their reach (violated_) at the step's start and
  /// searches their primitives' pairs again; false if a full search is needed instead.
  bool localSearch(const std::vector<Vec4f>& X0, const std::vector<Vec4f>& X1);
  void grownSearch();
  void addVt(int p, int t, float d);
  void addEe(int e1, int e2, float d);
  bool pairAllowed(int layerA, int layerB) const {
    return layerA != layerB || params_.selfCollision;
  }
  /// Marks @p a and @p b (if >= 0) and the vertices within selfRings - 1 edges of them
  /// (the searches' O(1) form of topologicallyNear, one query at a time).
  void markNear(int a, int b);
  bool nearMarked(int v) const { return topoMark_[v] == topoSerial_; }
  /// Whether b is within selfRings - 1 edges of a (or a itself); ring_ lists them.
  bool topologicallyNear(int a, int b) const;
  /// A pair within one layer closer than selfRings in the mesh graph (not tested); pairs
  /// of different layers never are (a connected component lies in one layer).
  bool selfNearVt(int p, const Vec3i& f) const {
    return layer_[p] == layer_[f[0]] &&
           (topologicallyNear(p, f[0]) || topologicallyNear(p, f[1]) || topologicallyNear(p, f[2]));
  }
  bool selfNearEe(int p, int q, int r, int s) const {
    return layer_[p] == layer_[r] && (topologicallyNear(p, r) || topologicallyNear(p, s) ||
                                      topologicallyNear(q, r) || topologicallyNear(q, s));
  }
  int gridLayerOf(int layer) const { return gridLayers_ == 1 ? 0 : layer; }
  bool cellRange(const Vec4f& lo, const Vec4f& hi, float pad, int* c) const;
  /// The per-step reach check and path lengths; false if a vertex left its reach.
  bool checkReach(const std::vector<Vec4f>& x0, const std::vector<Vec4f>& x1);
  /// One detection/response pass; @p onlyTouched: pairs with a vertex moved last pass.
  int narrowPass(ClothSolver& s, bool onlyTouched, long pass);
  struct FilterCounts {
    long bound = 0, rebases = 0;
  };
  /// Outcomes of the cheap tests.
  enum FilterResult : int {
    kSkip = 0,           ///< apart by more than the detection distance over the step
    kCubic = 1,          ///< may become coplanar: the cubic (and the proximity) decides
    kProximityOnly = 2,  ///< cannot become coplanar (Bernstein signs) but may end close
  };
  /// The cheap tests of a pair (path-length bound, swept boxes, Bernstein signs, the
  /// distance bound at the end); on kSkip re-bases the pair. Writes nothing but @p k and
  /// @p n.
  int filterVt(VtPair& k, FilterCounts& n) const;
  int filterEe(EePair& k, FilterCounts& n) const;
  /// The cubic (if @p mayCross), else the proximity at the step's end, the response, and
  /// an exact re-base.
  bool exactVt(ClothSolver& s, VtPair& k, long pass, bool mayCross);
  bool exactEe(ClothSolver& s, EePair& k, long pass, bool mayCross);
  /// @p lowerFirst / @p lowerSecond: whether the first / second primitive (vertex or
  /// edge 1: idx 0 or 0-1; triangle or edge 2: the rest) is the lower layer of an ordered hit.
  /// @p sideHint: the side (+-1) to separate to along @p normal, 0: the side at the step's
  /// start; @p ordered: a layer-order hit (the lower part's masses are weighted).
  bool respond(ClothSolver& s, const int* idx, const float* c, const Vec3f& normal,
               int sideHint, bool ordered, long pass, int splitAt, int lowerPart);
  Vec3f vertexNormal(const std::vector<Vec4f>& x, int v) const;
  Vec3f edgeNormal(const std::vector<Vec4f>& x, int e) const;
  int edgeId(int a, int b) const;

  ClothCcdParams params_;
  std::vector<int> layer_;
  int layerCount_ = 0, gridLayers_ = 1;
  std::vector<Vec3i> faces_;
  std::vector<int> edges_;       ///< 2 per edge, (min, max)
  std::vector<int> edgeFaces_;   ///< 2 per edge, -1 if none
  std::vector<int> vertFaceStart_, vertFaces_;  ///< CSR vertex -> faces
  std::vector<int> vertEdgeStart_, vertEdges_;  ///< CSR vertex -> edges
  std::vector<int> ringStart_, ring_;  ///< CSR vertex -> vertices 1 .. selfRings - 1 edges away, sorted
  std::vector<int> topoMark_;  ///< markNear's marks (topoSerial_ = marked)
  int topoSerial_ = 0;
  std::vector<char> borderVertex_;  ///< on a border edge (an edge with one face)
  std::vector<float> invMass_;

  // The cache: reference positions, reaches, pairs.
  std::vector<Vec4f> ref_;
  std::vector<float> rmot_;  ///< motion reach, adapted (doubled on a violation)
  std::vector<float> reach_, reach2_, triReach_, edgeReach_;
  std::vector<float> dlb_;   ///< lower bound of the one-ring's distance to other layers
  std::vector<char> grown_, violated_, vertActive_;
  std::vector<float> meanWeight_;  ///< 1 for the vertices in pairs (the mean motion's)
  float meanCount_ = 0.0f;
  std::vector<char> triActive_, edgeActive_, triGrown_, edgeGrown_;
  std::vector<VtPair> vt_;
  std::vector<EePair> ee_;
  Vec4f u0_ = Vec4f::Zero();     ///< the common translation at the last step's end
  Vec4f uStep_ = Vec4f::Zero();  ///< its predicted change over the next step

  // Per step.
  const std::vector<Vec4f>* x0_ = nullptr;
  std::vector<Vec4f>* x1_ = nullptr;
  Vec4f u1_ = Vec4f::Zero();
  std::vector<float> pathLength_;  ///< L_i: path relative to the common translation
  std::vector<long> touched_;  ///< serial of the pass that last moved a vertex, -1
  std::vector<int> movedNow_, movedLast_;  ///< vertices moved in this / the last pass
  std::vector<int> vertVtStart_, vertVt_, vertEeStart_, vertEe_;  ///< CSR vertex -> pairs
  std::vector<long> vtStamp_, eeStamp_;
  std::vector<int> touchedVt_, touchedEe_, cursor_;
  std::vector<std::vector<int>> chunkExact_;  ///< per filter chunk: pairs for the cubic
  std::vector<FilterCounts> chunkCounts_;
  long passSerial_ = 0;
  int stepSerial_ = 0;
  bool outOfReach_ = false;

  // Scratch of the search (capacity kept).
  std::vector<std::uint64_t> occ_, dilA_, dilB_;
  std::vector<std::uint8_t> dist_;
  std::vector<Vec4f> triLo_, triHi_, edgeLo_, edgeHi_;
  LayerGrid triGrid_, edgeGrid_, vertGrid_;
  std::vector<int> stamp_, vertStamp_;
  int stampSerial_ = 0;
  float rmotMax_ = 0.0f;      ///< the largest motion reach of the last full search
  float reachGrowth_ = 0.0f;  ///< the most a local search grew a reach since then
  bool distanceBoundsUsed_ = true;  ///< reaches from dlb_ (false: every vertex near)
  std::vector<Vec4f> searchRef_;  ///< reference positions at the last full search
  std::vector<float> pathRef_;    ///< L_ at each vertex's reference (0 at the search)
  std::vector<int> moved_, movedTris_, movedEdges_;
  std::vector<char> movedMark_, triMoved_, edgeMoved_;
  Vec3f gridMin_ = Vec3f::Zero();
  float invCell_ = 1.0f;
  int dims_[3] = {1, 1, 1};
  int cells_ = 1;

  long hits_ = 0, unresolved_ = 0, searches_ = 0;
  int framesSinceSearch_ = 0;
  std::vector<Vec4f> lastX_;
  ClothCcdStats frame_;
};

/// @brief The former name (one model, all pairs): now a layer collider.
using ClothSelfCollider = ClothLayerCollider;

}  // namespace simulcap
