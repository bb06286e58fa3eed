#include "cloth/ClothLayerTopology.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

#include "cloth/ClothModel.h"

namespace simulcap {

std::vector<int> ClothLayerTopology::componentLayers(const ClothModel& model) {
  const int n = model.vertexCount();
  std::vector<int> parent(n);
  for (int i = 0; i < n; ++i) parent[i] = i;
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (const Vec3i& f : model.faces()) {
    for (int k = 1; k < 3; ++k) {
      const int a = find(f[0]), b = find(f[k]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<int> label(n, -1), layer(n);
  int next = 0;
  for (int i = 0; i < n; ++i) {
    const int r = find(i);
    if (label[r] < 0) label[r] = next++;
    layer[i] = label[r];
  }
  return layer;
}

ClothLayerTopology::ClothLayerTopology(std::vector<Vec3i> faces, std::vector<int> layerOfVertex,
                                       int ringEdges)
    : layer_(std::move(layerOfVertex)), faces_(std::move(faces)) {
  const int n = static_cast<int>(layer_.size());
  for (int v = 0; v < n; ++v) {
    if (layer_[v] < 0) throw std::invalid_argument("ClothLayerCollider: negative layer id");
    layerCount_ = std::max(layerCount_, layer_[v] + 1);
  }
  for (std::size_t t = 0; t < faces_.size(); ++t) {
    const Vec3i& f = faces_[t];
    if (layer_[f[0]] != layer_[f[1]] || layer_[f[0]] != layer_[f[2]]) {
      throw std::invalid_argument("ClothLayerCollider: face " + std::to_string(t) +
                                  " has vertices in different layers");
    }
  }
  // Edges (unique, sorted by (min, max)) and their faces.
  std::vector<std::pair<int, int>> e;
  e.reserve(faces_.size() * 3);
  for (const Vec3i& f : faces_) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      e.emplace_back(std::min(a, b), std::max(a, b));
    }
  }
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  const int nE = static_cast<int>(e.size()), nT = static_cast<int>(faces_.size());
  edges_.reserve(2 * e.size());
  for (const auto& p : e) edges_.push_back(p.first), edges_.push_back(p.second);
  edgeFaces_.assign(2 * nE, -1);
  for (int t = 0; t < nT; ++t) {
    const Vec3i& f = faces_[t];
    for (int k = 0; k < 3; ++k) {
      const std::pair<int, int> key(std::min(f[k], f[(k + 1) % 3]), std::max(f[k], f[(k + 1) % 3]));
      const int id = static_cast<int>(std::lower_bound(e.begin(), e.end(), key) - e.begin());
      int* slot = &edgeFaces_[2 * id];
      if (slot[0] < 0) slot[0] = t;
      else if (slot[1] < 0) slot[1] = t;
    }
  }
  // CSR vertex -> faces and vertex -> edges.
  vertFaceStart_.assign(n + 1, 0);
  for (const Vec3i& f : faces_) {
    for (int k = 0; k < 3; ++k) ++vertFaceStart_[f[k] + 1];
  }
  for (int v = 0; v < n; ++v) vertFaceStart_[v + 1] += vertFaceStart_[v];
  vertFaces_.resize(vertFaceStart_[n]);
  std::vector<int> cur(vertFaceStart_.begin(), vertFaceStart_.end() - 1);
  for (int t = 0; t < nT; ++t) {
    for (int k = 0; k < 3; ++k) vertFaces_[cur[faces_[t][k]]++] = t;
  }
  vertEdgeStart_.assign(n + 1, 0);
  for (int i = 0; i < 2 * nE; ++i) ++vertEdgeStart_[edges_[i] + 1];
  for (int v = 0; v < n; ++v) vertEdgeStart_[v + 1] += vertEdgeStart_[v];
  vertEdges_.resize(vertEdgeStart_[n]);
  cur.assign(vertEdgeStart_.begin(), vertEdgeStart_.end() - 1);
  for (int i = 0; i < nE; ++i) {
    vertEdges_[cur[edges_[2 * i]]++] = i;
    vertEdges_[cur[edges_[2 * i + 1]]++] = i;
  }
  // Every vertex's topological neighbourhood, the vertices 1 .. ringEdges - 1 edges away
  // (breadth-first over the edges), sorted, as CSR.
  ringStart_.assign(n + 1, 0);
  ring_.clear();
  if (ringEdges > 1) {
    std::vector<int> depth(n, -1), frontier, next, found;
    for (int v = 0; v < n; ++v) {
      found.clear();
      frontier.assign(1, v);
      depth[v] = 0;
      for (int d = 1; d < ringEdges && !frontier.empty(); ++d) {
        next.clear();
        for (int a : frontier) {
          for (int i = vertEdgeStart_[a]; i < vertEdgeStart_[a + 1]; ++i) {
            const int ed = vertEdges_[i];
            const int b = edges_[2 * ed] == a ? edges_[2 * ed + 1] : edges_[2 * ed];
            if (depth[b] >= 0) continue;
            depth[b] = d;
            next.push_back(b);
            found.push_back(b);
          }
        }
        frontier.swap(next);
      }
      depth[v] = -1;
      for (int b : found) depth[b] = -1;
      std::sort(found.begin(), found.end());
      ring_.insert(ring_.end(), found.begin(), found.end());
      ringStart_[v + 1] = static_cast<int>(ring_.size());
    }
  }
  borderVertex_.assign(n, 0);
  for (int i = 0; i < nE; ++i) {
    if (edgeFaces_[2 * i + 1] < 0) borderVertex_[edges_[2 * i]] = borderVertex_[edges_[2 * i + 1]] = 1;
  }
}

int ClothLayerTopology::edgeId(int a, int b) const {
  const int lo = std::min(a, b), hi = std::max(a, b);
  for (int i = vertEdgeStart_[lo]; i < vertEdgeStart_[lo + 1]; ++i) {
    const int e = vertEdges_[i];
    if (edges_[2 * e] == lo && edges_[2 * e + 1] == hi) return e;
  }
  return -1;
}

Vec3f ClothLayerTopology::vertexNormal(const std::vector<Vec4f>& x, int v) const {
  Vec3f nrm = Vec3f::Zero();
  for (int i = vertFaceStart_[v]; i < vertFaceStart_[v + 1]; ++i) {
    const Vec3i& f = faces_[vertFaces_[i]];
    nrm += toVec3(x[f[1]] - x[f[0]]).cross(toVec3(x[f[2]] - x[f[0]]));
  }
  const float len = nrm.norm();
  return len > 0.0f ? Vec3f(nrm / len) : Vec3f::Zero();
}

Vec3f ClothLayerTopology::edgeNormal(const std::vector<Vec4f>& x, int e) const {
  Vec3f nrm = Vec3f::Zero();
  for (int k = 0; k < 2; ++k) {
    const int t = edgeFaces_[2 * e + k];
    if (t < 0) continue;
    const Vec3i& f = faces_[t];
    nrm += toVec3(x[f[1]] - x[f[0]]).cross(toVec3(x[f[2]] - x[f[0]])).normalized();
  }
  const float len = nrm.norm();
  return len > 0.0f ? Vec3f(nrm / len) : Vec3f::Zero();
}

}  // namespace simulcap
