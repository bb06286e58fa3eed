#pragma once
/// @file ClothParallel.h
/// @brief The cloth loops' static split into parts (internal to libcore/cloth): part p of
/// [0, n) is always the same contiguous range and runs on the same thread in every call,
/// so a thread mostly reads what it wrote itself in the previous pass, and results do not
/// depend on the thread count (each part computes the same values whoever runs it).

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace simulcap::cloth_parallel {

/// @brief Runs f(part) for part in [0, parts) with a static part-to-thread mapping, inline
/// for a single part.
template <class F>
void forParts(int parts, const F& f) {
  if (parts <= 1) {
    f(0);
    return;
  }
  tbb::parallel_for(
      tbb::blocked_range<int>(0, parts, 1),
      [&](const tbb::blocked_range<int>& r) {
        for (int part = r.begin(); part != r.end(); ++part) f(part);
      },
      tbb::static_partitioner());
}

/// @brief Start of part @p part of [0, n) split into @p parts nearly equal ranges.
inline int partBegin(int n, int part, int parts) {
  return static_cast<int>(static_cast<long long>(n) * part / parts);
}

}  // namespace simulcap::cloth_parallel
