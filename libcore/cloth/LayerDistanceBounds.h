#pragma once
/// @file LayerDistanceBounds.h
/// @brief Lower bounds of the distance from every vertex's one-ring to the other layers of a
/// layered cloth mesh, by a coarse Chebyshev distance transform of each layer's triangle
/// boxes and vertices on a uniform grid (bit rows along x, one 3x3x3 dilation per distance
/// unit: Danielsson 1980's chessboard metric, here by bit-parallel morphology). Cells are
/// at least the longest edge, so that a vertex's one-ring lies in the 3x3x3 cells around
/// it: at Chebyshev distance k (cells) from the nearest cell a layer occupies it is at
/// least (k - 2) cells from that layer, D_i = (k - 2) cells. ClothContactCache uses them
/// for the reaches of far vertices.

#include <cstdint>
#include <vector>

#include "cloth/ClothState.h"

namespace simulcap {

class ClothLayerTopology;

/// Distances up to this (m) are resolved; farther counts as this far (a far vertex's reach
/// is then some 0.45 x 0.4 m = 18 cm: beyond any motion within a frame).
constexpr float kDistanceTransformRange = 0.4f;
/// At most this many cells (coarser cells beyond): 1 bit each per layer dilation, and one
/// distance byte each per layer.
constexpr double kMaxDistanceTransformCells = 1.0e6;

/// @brief Scratch of layerDistanceBounds (capacity kept between calls).
struct LayerDistanceScratch {
  std::vector<std::uint64_t> occupied, dilatedX, dilatedXY;
  std::vector<std::uint8_t> distance;  ///< per layer and cell, in cells; 255: not reached
};

/// @brief D_i for every vertex (@p bound, size vertexCount(); m): a lower bound of the
/// distance of vertex i's one-ring at @p x to every other layer's triangles and vertices
/// (up to kDistanceTransformRange). @p triLo / @p triHi: the triangles' boxes at @p x;
/// @p maxEdge: the longest edge; cells are at least max(maxEdge, @p minCell).
void layerDistanceBounds(const ClothLayerTopology& topology, const std::vector<Vec4f>& x,
                         const std::vector<Vec4f>& triLo, const std::vector<Vec4f>& triHi,
                         float maxEdge, float minCell, std::vector<float>& bound,
                         LayerDistanceScratch& scratch);

}  // namespace simulcap
