#pragma once
/// @file LayerInversions.h
/// @brief Static repair of layer inversions between garments, e.g. after dressing garments
/// that were made (or skinned) independently: a teleport before simulating, not a simulated
/// motion (the CCD of the next steps, ClothLayerCollider, keeps the order).
///
/// Needs only the solver's positions (ClothSolver::state().x, changed in place; velocities
/// are kept), the layered mesh's topology (ClothLayerTopology: faces, a layer per vertex,
/// edges and their faces, border vertices; e.g. ClothLayerCollider::topology()), and two of
/// the CCD's constants: the separation eta and the cosine above which two surfaces count as
/// stacked (ClothCcdParams::eta, layerOrderMinCos).

#include "cloth/ClothLayerTopology.h"

namespace simulcap {

class ClothSolver;

/// @brief Every vertex whose closest triangle of another layer within @p depth (m) has
/// stacked normals (n_vertex . n_feature > @p layerOrderMinCos, n_feature the triangle's
/// normal or, at an edge or corner, the pseudo-normal) and a closest point off that
/// garment's border is put on its side of the layer order (higher layer ids outside) at
/// @p eta: an upper vertex on the wrong (inner) side is moved out along the normal by
/// eta - d; a lower vertex on the outer side of an upper triangle moves the triangle out by
/// d + eta instead (nothing is pushed towards the body). Repeated up to @p iterations times
/// while anything moved. Returns the number of moves.
int resolveLayerInversions(ClothSolver& s, const ClothLayerTopology& topology, float eta,
                           float layerOrderMinCos, float depth = 0.03f, int iterations = 8);

}  // namespace simulcap
