#pragma once
/// @file UniformGrid.h
/// @brief The uniform grid and the bucket lists (CSR) of the cloth module (internal to
/// libcore/cloth): the body collider's grid of swept triangle boxes, the CCD's grids of
/// cloth primitives, the solver's force entries per vertex.
///
/// GridFrame maps points to cells (origin, cell side, cells per axis; cell index (z ny + y)
/// nx + x). BucketLists holds items per bucket, compressed: bucket b lists
/// items[start[b] .. start[b + 1]). It is built in two passes over the items (count, then
/// fill), each over fixed chunks of the item range in parallel and merged in chunk order,
/// so every bucket lists its items in the order they were visited, for any thread count.

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstddef>
#include <vector>

#include "cloth/ClothParallel.h"
#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief A uniform grid over space: cells of side 1 / invCell from origin, dims per axis.
struct GridFrame {
  Vec3f origin = Vec3f::Zero();
  float invCell = 1.0f;
  int dims[3] = {1, 1, 1};

  int cellCount() const { return dims[0] * dims[1] * dims[2]; }
  int index(int x, int y, int z) const { return (z * dims[1] + y) * dims[0] + x; }
  /// @brief The cell of coordinate @p v along axis @p a, clamped to the grid.
  int clampedCell(float v, int a) const {
    return std::clamp(static_cast<int>((v - origin[a]) * invCell), 0, dims[a] - 1);
  }
  /// @brief The cells [c[a], c[3 + a]] that the box [lo - pad, hi + pad] overlaps (x, y, z
  /// of lo and hi; any type with operator[]), clamped; false if it misses the grid.
  template <class P>
  bool cellRange(const P& lo, const P& hi, float pad, int c[6]) const {
    for (int a = 0; a < 3; ++a) {
      const float l = (lo[a] - pad - origin[a]) * invCell;
      const float h = (hi[a] + pad - origin[a]) * invCell;
      if (h < 0.0f || l >= static_cast<float>(dims[a])) return false;
      c[a] = std::max(0, static_cast<int>(l));
      c[3 + a] = std::min(dims[a] - 1, static_cast<int>(h));
    }
    return true;
  }
  /// @brief f(base + cell index) for every cell of range @p c (z, then y, then x).
  template <class F>
  void forEachCell(const int c[6], int base, F&& f) const {
    for (int z = c[2]; z <= c[5]; ++z)
      for (int y = c[1]; y <= c[4]; ++y)
        for (int x = c[0]; x <= c[3]; ++x) f(base + index(x, y, z));
  }
};

/// @brief Items of type T in buckets, compressed (see the file comment).
template <class T>
struct BucketLists {
  std::vector<int> start;  ///< size buckets + 1
  std::vector<T> items;

  /// @brief Rebuilds from items 0 .. count - 1 in @p chunks fixed chunks (1: serial):
  /// visit(item, emit) calls emit(bucket, value) for each bucket the item goes to, the
  /// same calls in both passes; emit returns the value's slot in items in the fill pass,
  /// -1 in the counting pass. visit runs on several threads at once when chunks > 1.
  template <class Visit>
  void build(int buckets, int count, int chunks, const Visit& visit) {
    chunks = std::max(1, chunks);
    cursor_.assign(static_cast<std::size_t>(chunks) * buckets, 0);
    auto forChunks = [&](const auto& f) {
      if (chunks == 1) return f(0);
      tbb::parallel_for(tbb::blocked_range<int>(0, chunks, 1),
                        [&](const tbb::blocked_range<int>& r) {
                          for (int c = r.begin(); c != r.end(); ++c) f(c);
                        });
    };
    auto items0 = [&](int c) { return cloth_parallel::partBegin(count, c, chunks); };
    forChunks([&](int c) {  // counts per chunk and bucket
      int* n = cursor_.data() + static_cast<std::size_t>(c) * buckets;
      for (int it = items0(c); it < items0(c + 1); ++it)
        visit(it, [&](int b, const T&) {
          ++n[b];
          return -1;
        });
    });
    start.resize(static_cast<std::size_t>(buckets) + 1);
    int total = 0;  // each chunk's count becomes its first slot in the bucket
    for (int b = 0; b < buckets; ++b) {
      start[b] = total;
      for (int c = 0; c < chunks; ++c) {
        int& k = cursor_[static_cast<std::size_t>(c) * buckets + b];
        const int m = k;
        k = total;
        total += m;
      }
    }
    start[buckets] = total;
    items.resize(total);
    forChunks([&](int c) {
      int* cursor = cursor_.data() + static_cast<std::size_t>(c) * buckets;
      for (int it = items0(c); it < items0(c + 1); ++it)
        visit(it, [&](int b, const T& value) {
          const int slot = cursor[b]++;
          items[slot] = value;
          return slot;
        });
    });
  }

 private:
  std::vector<int> cursor_;  ///< per chunk and bucket: count, then cursor
};

}  // namespace simulcap
