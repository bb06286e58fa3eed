#pragma once
/// @file ClothLayerTopology.h
/// @brief The mesh graph of layered cloth as the cloth-cloth collision reads it: faces,
/// unique edges and their faces, vertex -> faces / edges adjacency, border vertices, a layer
/// id per vertex (a garment), and for self-collision every vertex's topological
/// neighbourhood (the vertices fewer than selfRings edges away). Built once per collider;
/// positions are not part of it.

#include <algorithm>
#include <vector>

#include "cloth/ClothState.h"

namespace simulcap {

class ClothModel;

/// @brief Faces, edges and layers of a cloth mesh, with the adjacency the CCD needs.
class ClothLayerTopology {
 public:
  ClothLayerTopology() = default;
  /// @brief Checks the layers (one per vertex, >= 0, a face's three vertices share one:
  /// std::invalid_argument otherwise) and builds the adjacency; @p ringEdges > 1: also the
  /// neighbourhoods of vertices 1 .. ringEdges - 1 edges away (topologicallyNear).
  ClothLayerTopology(std::vector<Vec3i> faces, std::vector<int> layerOfVertex, int ringEdges);

  /// @brief Connected components of @p model's faces, numbered in the order of their
  /// lowest vertex (an isolated vertex is its own layer).
  static std::vector<int> componentLayers(const ClothModel& model);

  int vertexCount() const { return static_cast<int>(layer_.size()); }
  int triangleCount() const { return static_cast<int>(faces_.size()); }
  int edgeCount() const { return static_cast<int>(edges_.size() / 2); }
  /// @brief Layers: 1 + the largest id (0 without vertices).
  int layerCount() const { return layerCount_; }
  const std::vector<int>& layers() const { return layer_; }
  int layer(int v) const { return layer_[v]; }
  const std::vector<Vec3i>& faces() const { return faces_; }
  const Vec3i& face(int t) const { return faces_[t]; }
  /// @brief Endpoint @p k (0, 1) of edge @p e; edges are unique and sorted by (min, max).
  int edgeVertex(int e, int k) const { return edges_[2 * e + k]; }
  /// @brief Face @p k (0, 1) of edge @p e, -1 if none (a border edge has one).
  int edgeFace(int e, int k) const { return edgeFaces_[2 * e + k]; }
  /// @brief Whether vertex @p v is on a border edge (an edge with one face).
  bool isBorderVertex(int v) const { return borderVertex_[v] != 0; }
  /// @brief Faces of vertex @p v: indices [facesBegin(v), facesEnd(v)) of vertexFace().
  int facesBegin(int v) const { return vertFaceStart_[v]; }
  int facesEnd(int v) const { return vertFaceStart_[v + 1]; }
  int vertexFace(int i) const { return vertFaces_[i]; }
  /// @brief Edges of vertex @p v: indices [edgesBegin(v), edgesEnd(v)) of vertexEdge().
  int edgesBegin(int v) const { return vertEdgeStart_[v]; }
  int edgesEnd(int v) const { return vertEdgeStart_[v + 1]; }
  int vertexEdge(int i) const { return vertEdges_[i]; }
  /// @brief The vertices 1 .. ringEdges - 1 edges from @p v, sorted: [ringBegin, ringEnd).
  const int* ringBegin(int v) const { return ring_.data() + ringStart_[v]; }
  const int* ringEnd(int v) const { return ring_.data() + ringStart_[v + 1]; }

  /// @brief Whether b is within ringEdges - 1 edges of a (or a itself).
  bool topologicallyNear(int a, int b) const {
    return a == b || std::binary_search(ringBegin(a), ringEnd(a), b);
  }
  /// @brief A vertex-triangle pair within one layer closer than ringEdges in the mesh
  /// graph (not tested: neighbours on the surface); pairs of different layers never are
  /// (a connected component lies in one layer).
  bool selfNearVt(int p, const Vec3i& f) const {
    return layer_[p] == layer_[f[0]] &&
           (topologicallyNear(p, f[0]) || topologicallyNear(p, f[1]) || topologicallyNear(p, f[2]));
  }
  /// @brief The same for edges (p, q) and (r, s).
  bool selfNearEe(int p, int q, int r, int s) const {
    return layer_[p] == layer_[r] && (topologicallyNear(p, r) || topologicallyNear(p, s) ||
                                      topologicallyNear(q, r) || topologicallyNear(q, s));
  }
  /// @brief The edge (a, b), -1 if none.
  int edgeId(int a, int b) const;
  /// @brief Unit sum of the area-weighted normals of @p v's faces at @p x (0 if none).
  Vec3f vertexNormal(const std::vector<Vec4f>& x, int v) const;
  /// @brief Unit sum of the unit normals of edge @p e's faces at @p x (0 if none).
  Vec3f edgeNormal(const std::vector<Vec4f>& x, int e) const;

 private:
  std::vector<int> layer_;
  int layerCount_ = 0;
  std::vector<Vec3i> faces_;
  std::vector<int> edges_;       ///< 2 per edge, (min, max)
  std::vector<int> edgeFaces_;   ///< 2 per edge, -1 if none
  std::vector<int> vertFaceStart_, vertFaces_;  ///< CSR vertex -> faces
  std::vector<int> vertEdgeStart_, vertEdges_;  ///< CSR vertex -> edges
  std::vector<int> ringStart_, ring_;  ///< CSR vertex -> vertices 1 .. ringEdges - 1 away, sorted
  std::vector<char> borderVertex_;
};

}  // namespace simulcap
