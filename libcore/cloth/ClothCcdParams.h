#pragma once
/// @file ClothCcdParams.h
/// @brief The constants (config "cloth.ccd") and the per-frame counters of the cloth-cloth
/// continuous collision (ClothCcd.h).

namespace simulcap {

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
  /// (more for far or fast vertices, see ClothContactCache.h).
  float reach = 0.005f;
  /// Largest motion reach: a vertex that leaves its reach has it doubled (up to this) at
  /// the next full search; it decays by a factor 3/4 per full search of beginFrame towards
  /// `reach` (ClothContactCache.h).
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

}  // namespace simulcap
