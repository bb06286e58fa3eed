#pragma once
/// @file ClothCcd.h
/// @brief Cloth-cloth continuous collision as a ClothHooks: ClothLayerCollider, between
/// garments (layers) and within them (self-collision), after Provot 1997 ("Collision and
/// self-collision handling in cloth model dedicated to design garments") and Bridson,
/// Fedkiw and Anderson 2002 ("Robust treatment of collisions, contact and friction for
/// cloth animation"). The method in pieces, each file with its formulas:
///
///   CcdKernels.h           the coplanarity cubic, its roots, the vertex-triangle and
///                          edge-edge impact tests, the cheap conservative filters
///   ClothLayerTopology.h   edges, adjacency, layers, self-collision neighbourhoods
///   ClothContactCache.h    the candidate pairs kept across steps: reference positions,
///                          reaches, the full and local searches (LayerDistanceBounds.h:
///                          the far vertices' distance bounds)
///   ClothImpactResponse.h  the narrow passes (filters, exact tests) and Provot's
///                          inelastic correction
///   garment/LayerInversions.h  the static repair of a dressing that starts interpenetrated
///   ClothCcdParams.h       the constants (config "cloth.ccd") and the counters

#include <vector>

#include "cloth/CcdKernels.h"
#include "cloth/ClothCcdParams.h"
#include "cloth/ClothContactCache.h"
#include "cloth/ClothImpactResponse.h"
#include "cloth/ClothLayerTopology.h"
#include "cloth/ClothState.h"

namespace simulcap {

class ClothSolver;
class ClothModel;

/// @brief Continuous collision between garments (layers) as a ClothHooks: vertex-triangle
/// and edge-edge pairs of different layers, and within a layer between primitives at least
/// ClothCcdParams::selfRings edges apart (self-collision), from a cache of candidate pairs
/// kept across steps and frames (ClothContactCache), so that a step tests only the pairs
/// that can touch (ClothImpactResponse).
///
/// Use: ClothHookPair<BodyCollider, ClothLayerCollider>: it must be the last hook that
/// moves vertices in afterStep (each step is assumed to start where its afterStep left
/// the vertices; changes between frames are noticed and searched afresh). Layers: an id
/// per vertex (e.g. the garment index; a face's vertices share a layer), or the model's
/// connected components. Pairs within one layer only with ClothCcdParams::selfCollision
/// (the default), and there without a preferred side.
///
/// A step: the reach check and the path lengths over all vertices (a vertex that left its
/// reach: a local search, or a full one at the step's start); then up to maxPasses passes,
/// the first over every cached pair, the later ones over the pairs of the vertices the
/// last one moved, until a pass finds no hit. A correction that takes a vertex out of its
/// reach triggers a search (up to kMaxCorrectionSearches per step) and a pass over every
/// pair again. Flat arrays kept between frames (no allocation once warm); results
/// identical for any thread count.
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
  static std::vector<int> componentLayers(const ClothModel& model) {
    return ClothLayerTopology::componentLayers(model);
  }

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
  const std::vector<int>& layers() const { return cache_.topology().layers(); }
  /// @brief Faces, edges, adjacency and layers (e.g. for resolveLayerInversions).
  const ClothLayerTopology& topology() const { return cache_.topology(); }
  /// @brief Hits resolved since construction (diagnostics).
  long hits() const { return response_.hits(); }
  /// @brief Steps that ended with a hit still unresolved after maxPasses.
  long unresolvedSteps() const { return unresolvedSteps_; }
  /// @brief Candidate searches since construction.
  long searches() const { return searches_; }
  /// @brief Counters of the current (or last) frame.
  const ClothCcdStats& frameStats() const { return frame_; }
  /// @brief The reach of vertex @p v (as the cache uses it now).
  float reachOf(int v) const { return cache_.reach(v); }
  /// @brief Checks the cache's invariant by brute force (tests; O(primitives^2)): the
  /// number of pairs that meet the criterion d <= eta + r_P + r_Q in the reference
  /// configuration but are not cached (0 when correct).
  long verifyCache() const { return cache_.verify(); }

 private:
  /// A full search at the step's start whose reaches cover the motion to x1 (@p u1: the
  /// common translation over the step).
  void searchAtStepStart(ClothSolver& s, const Vec4f& u1);

  ClothCcdParams params_;
  ClothContactCache cache_;
  ClothImpactResponse response_;
  ClothCcdStats frame_;
  long unresolvedSteps_ = 0, searches_ = 0;
  int framesSinceSearch_ = 0;
  std::vector<Vec4f> lastX_;  ///< the positions at the last endFrame
};

}  // namespace simulcap
