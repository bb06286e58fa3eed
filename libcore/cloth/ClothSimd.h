#pragma once
/// @file ClothSimd.h
/// @brief The batch scaffolding of the per-element loops (internal to libcore/cloth:
/// ClothKernels.cpp, ClothXpbd.cpp). A loop over springs or hinges takes them kBatch at a
/// time: it gathers their vertices' float4 positions into small structure-of-arrays
/// buffers in L1 (a 4x4 transpose per four elements), runs one branch-free loop of fixed
/// length over the batch that GCC vectorises, and scatters the results back. A short
/// last batch repeats its last element in the lanes past the end (computed, discarded).
///
/// Hand-written for the speed of the per-step loops: SSE intrinsics for the 4x4
/// transposes, a plain loop where SSE is missing.

#include <algorithm>

#include "cloth/ClothState.h"

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

// On x86-64 Linux the per-element kernels are compiled for AVX-512, AVX2 and the SSE2
// baseline and the loader picks the widest the CPU has (GCC/Clang function
// multiversioning). The module is built with -ffp-contract=off, so no clone fuses a
// multiply-add and all of them round identically: results do not depend on the CPU's
// vector width. Off under SIMULCAP_NATIVE (libcore/CMakeLists.txt).
#if defined(__x86_64__) && defined(__linux__) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(SIMULCAP_CLOTH_NO_CLONES)
#define SIMULCAP_CLOTH_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define SIMULCAP_CLOTH_CLONES
#endif

namespace simulcap::cloth_simd {

/// Elements per batch.
inline constexpr int kBatch = 64;

/// Element index of batch lane @p i of a batch of @p n elements from @p base: lanes past
/// the last element repeat it.
inline int lane(int base, int i, int n) { return base + (i < n ? i : n - 1); }

/// px[0..3], py, pz (and pw if given) = the lanes of x[idx[0..3]].
inline void gather4(const Vec4f* x, const int* idx, float* px, float* py, float* pz,
                    float* pw = nullptr) {
#if defined(__SSE__)
  __m128 r0 = _mm_load_ps(x[idx[0]].data());
  __m128 r1 = _mm_load_ps(x[idx[1]].data());
  __m128 r2 = _mm_load_ps(x[idx[2]].data());
  __m128 r3 = _mm_load_ps(x[idx[3]].data());
  _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
  _mm_store_ps(px, r0);
  _mm_store_ps(py, r1);
  _mm_store_ps(pz, r2);
  if (pw) _mm_store_ps(pw, r3);
#else
  for (int k = 0; k < 4; ++k) {
    const Vec4f& q = x[idx[k]];
    px[k] = q[0], py[k] = q[1], pz[k] = q[2];
    if (pw) pw[k] = q[3];
  }
#endif
}

/// The batch's float4 lanes of V element vertices: out[4 j + c][i] = lane c of
/// x[idx[j][i]] for vertex j of lane i (c = 3: the w lane).
template <int V>
inline void gatherBatch(const Vec4f* x, const int (&idx)[V][kBatch], float (&out)[4 * V][kBatch]) {
  for (int i = 0; i < kBatch; i += 4) {
    for (int j = 0; j < V; ++j)
      gather4(x, idx[j] + i, out[4 * j] + i, out[4 * j + 1] + i, out[4 * j + 2] + i,
              out[4 * j + 3] + i);
  }
}

/// Writes (fx[k], fy[k], fz[k], 0) to out[dst[k]] for k = 0..3, and its negation to
/// out[neg[k]] if @p neg is given.
inline void scatter4(const float* fx, const float* fy, const float* fz, Vec4f* out,
                     const int* dst, const int* neg = nullptr) {
#if defined(__SSE__)
  __m128 r0 = _mm_load_ps(fx);
  __m128 r1 = _mm_load_ps(fy);
  __m128 r2 = _mm_load_ps(fz);
  __m128 r3 = _mm_setzero_ps();
  _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
  _mm_store_ps(out[dst[0]].data(), r0);
  _mm_store_ps(out[dst[1]].data(), r1);
  _mm_store_ps(out[dst[2]].data(), r2);
  _mm_store_ps(out[dst[3]].data(), r3);
  if (neg) {
    const __m128 z = _mm_setzero_ps();
    _mm_store_ps(out[neg[0]].data(), _mm_sub_ps(z, r0));
    _mm_store_ps(out[neg[1]].data(), _mm_sub_ps(z, r1));
    _mm_store_ps(out[neg[2]].data(), _mm_sub_ps(z, r2));
    _mm_store_ps(out[neg[3]].data(), _mm_sub_ps(z, r3));
  }
#else
  for (int k = 0; k < 4; ++k) {
    const Vec4f f(fx[k], fy[k], fz[k], 0.0f);
    out[dst[k]] = f;
    if (neg) out[neg[k]] = Vec4f::Zero() - f;
  }
#endif
}

/// Writes (fx[i], fy[i], fz[i], 0) to out[dst[i]] for the first @p n lanes (scatter4 for
/// every full group of four), and the negation to out[neg[i]] if @p neg is given.
inline void scatter(const float* fx, const float* fy, const float* fz, Vec4f* out,
                    const int* dst, int n, const int* neg = nullptr) {
  const int n4 = n & ~3;
  for (int i = 0; i < n4; i += 4)
    scatter4(fx + i, fy + i, fz + i, out, dst + i, neg ? neg + i : nullptr);
  for (int i = n4; i < n; ++i) {
    const Vec4f f(fx[i], fy[i], fz[i], 0.0f);
    out[dst[i]] = f;
    if (neg) out[neg[i]] = Vec4f::Zero() - f;
  }
}

}  // namespace simulcap::cloth_simd
