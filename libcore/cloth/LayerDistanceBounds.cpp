#include "cloth/LayerDistanceBounds.h"

#include <algorithm>

#include "cloth/ClothLayerTopology.h"

namespace simulcap {
namespace {

/// Cells are this much larger than the longest edge (and 1 um more), so that rounding never
/// puts an edge's two ends two cells apart.
constexpr float kCellSlackFactor = 1.001f;
constexpr float kCellSlack = 1e-6f;
/// A grid over the cell limit gets cells this much larger until it fits.
constexpr float kCellGrowth = 1.5f;
/// Dilations at most: a distance is one byte, 255 reserved for "not reached".
constexpr int kMaxDilations = 250;
constexpr std::uint8_t kUnreached = 255;
/// A vertex's one-ring lies in the 3x3x3 cells around its own (cells >= the longest edge):
/// its distance to a cell k cells away is at least k - this many cells.
constexpr int kOneRingCells = 2;

/// Bits of cells of a 3D grid, rows along x of @p words 64-bit words.
struct BitGrid {
  int nx = 1, ny = 1, nz = 1, words = 1;
  std::size_t size() const { return static_cast<std::size_t>(ny) * nz * words; }
  std::size_t row(int y, int z) const { return (static_cast<std::size_t>(z) * ny + y) * words; }
};

}  // namespace

void layerDistanceBounds(const ClothLayerTopology& topology, const std::vector<Vec4f>& x,
                         const std::vector<Vec4f>& triLo, const std::vector<Vec4f>& triHi,
                         float maxEdge, float minCell, std::vector<float>& bound,
                         LayerDistanceScratch& scratch) {
  const int n = topology.vertexCount(), nT = topology.triangleCount();
  const int layerCount = topology.layerCount();
  const std::vector<int>& layer = topology.layers();
  float cell = std::max(maxEdge, minCell) * kCellSlackFactor + kCellSlack;
  Vec4f lo = x[0], hi = x[0];
  for (int v = 0; v < n; ++v) lo = lo.cwiseMin(x[v]), hi = hi.cwiseMax(x[v]);
  BitGrid g;
  for (;;) {
    g.nx = static_cast<int>((hi[0] - lo[0]) / cell) + 1;
    g.ny = static_cast<int>((hi[1] - lo[1]) / cell) + 1;
    g.nz = static_cast<int>((hi[2] - lo[2]) / cell) + 1;
    if (static_cast<double>(g.nx) * g.ny * g.nz <= kMaxDistanceTransformCells) break;
    cell *= kCellGrowth;
  }
  g.words = (g.nx + 63) / 64;
  const float inv = 1.0f / cell;
  const int na[3] = {g.nx, g.ny, g.nz};
  auto cellOf = [&](float c, int a) {
    return std::clamp(static_cast<int>((c - lo[a]) * inv), 0, na[a] - 1);
  };
  const std::size_t cells = static_cast<std::size_t>(g.nx) * g.ny * g.nz;
  const int kMax = std::min(kMaxDilations, static_cast<int>(kDistanceTransformRange / cell) + 2);
  std::vector<std::uint64_t>& occ = scratch.occupied;
  std::vector<std::uint64_t>& dilA = scratch.dilatedX;
  std::vector<std::uint64_t>& dilB = scratch.dilatedXY;
  scratch.distance.assign(cells * layerCount, kUnreached);
  const std::size_t words = g.size();
  const std::uint64_t lastMask =
      (g.nx % 64 == 0) ? ~std::uint64_t(0) : ((std::uint64_t(1) << (g.nx % 64)) - 1);
  auto cellIndex = [&](int cx, int cy, int cz) {
    return (static_cast<std::size_t>(cz) * g.ny + cy) * g.nx + cx;
  };
  for (int l = 0; l < layerCount; ++l) {
    std::uint8_t* dist = scratch.distance.data() + cells * l;
    occ.assign(words, 0);
    bool any = false;
    auto occupy = [&](int cx, int cy, int cz) {
      occ[g.row(cy, cz) + cx / 64] |= std::uint64_t(1) << (cx % 64);
      dist[cellIndex(cx, cy, cz)] = 0;
    };
    for (int t = 0; t < nT; ++t) {
      if (layer[topology.face(t)[0]] != l) continue;
      any = true;
      int c0[3], c1[3];
      for (int a = 0; a < 3; ++a) c0[a] = cellOf(triLo[t][a], a), c1[a] = cellOf(triHi[t][a], a);
      for (int z = c0[2]; z <= c1[2]; ++z)
        for (int y = c0[1]; y <= c1[1]; ++y)
          for (int cx = c0[0]; cx <= c1[0]; ++cx) occupy(cx, y, z);
    }
    for (int v = 0; v < n; ++v) {  // vertices too (a layer may have vertices in no face)
      if (layer[v] != l) continue;
      any = true;
      occupy(cellOf(x[v][0], 0), cellOf(x[v][1], 1), cellOf(x[v][2], 2));
    }
    if (!any) continue;
    dilA.resize(words);
    dilB.resize(words);
    for (int k = 1; k <= kMax; ++k) {
      for (std::size_t r = 0; r < words; r += g.words) {  // along x
        for (int w = 0; w < g.words; ++w) {
          const std::uint64_t a = occ[r + w];
          std::uint64_t b = a | (a << 1) | (a >> 1);
          if (w > 0) b |= occ[r + w - 1] >> 63;
          if (w + 1 < g.words) b |= occ[r + w + 1] << 63;
          if (w + 1 == g.words) b &= lastMask;
          dilA[r + w] = b;
        }
      }
      for (int z = 0; z < g.nz; ++z)  // along y
        for (int y = 0; y < g.ny; ++y)
          for (int w = 0; w < g.words; ++w) {
            std::uint64_t b = dilA[g.row(y, z) + w];
            if (y > 0) b |= dilA[g.row(y - 1, z) + w];
            if (y + 1 < g.ny) b |= dilA[g.row(y + 1, z) + w];
            dilB[g.row(y, z) + w] = b;
          }
      bool grew = false;
      for (int z = 0; z < g.nz; ++z)  // along z, and the cells reached at distance k
        for (int y = 0; y < g.ny; ++y)
          for (int w = 0; w < g.words; ++w) {
            std::uint64_t b = dilB[g.row(y, z) + w];
            if (z > 0) b |= dilB[g.row(y, z - 1) + w];
            if (z + 1 < g.nz) b |= dilB[g.row(y, z + 1) + w];
            std::uint64_t fresh = b & ~occ[g.row(y, z) + w];
            if (fresh) grew = true;
            while (fresh) {
              const int bit = __builtin_ctzll(fresh);
              fresh &= fresh - 1;
              dist[cellIndex(64 * w + bit, y, z)] = static_cast<std::uint8_t>(k);
            }
            dilA[g.row(y, z) + w] = b;
          }
      occ.swap(dilA);
      if (!grew) break;
    }
  }
  for (int v = 0; v < n; ++v) {
    const std::size_t c = cellIndex(cellOf(x[v][0], 0), cellOf(x[v][1], 1), cellOf(x[v][2], 2));
    int k = kUnreached;
    for (int l = 0; l < layerCount; ++l) {
      if (l != layer[v]) k = std::min<int>(k, scratch.distance[cells * l + c]);
    }
    // Not reached within kMax dilations (or no other layer): at least kMax + 1.
    const int kk = k == kUnreached ? kMax + 1 : k;
    bound[v] = static_cast<float>(std::max(0, kk - kOneRingCells)) * cell;
  }
}

}  // namespace simulcap
