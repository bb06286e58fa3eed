#include "cloth/ClothKernels.h"

#include <algorithm>
#include <cmath>

#include "cloth/ClothForces.h"

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

// On x86-64 Linux the three kernels are compiled for AVX-512, AVX2 and the SSE2 baseline
// and the loader picks the widest the CPU has (GCC/Clang function multiversioning). The
// module is built with -ffp-contract=off, so no clone fuses a multiply-add and all of them
// round identically: results do not depend on the CPU's vector width either.
#if defined(__x86_64__) && defined(__linux__) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(SIMULCAP_CLOTH_NO_CLONES)
#define SIMULCAP_CLOTH_CLONES \
  __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define SIMULCAP_CLOTH_CLONES
#endif

namespace simulcap {

namespace {

/// Elements per inner batch: their vertices are gathered into small local SoA arrays (in
/// L1), one branch-free loop of fixed length over the batch does the math (vectorised),
/// and the results are written back. A short last batch is padded with copies of its last
/// element, computed and discarded.
constexpr int kBatch = 64;

/// Copies x, y, z of the positions x[idx[0..3]] into px[0..3], py[0..3], pz[0..3] (a 4x4
/// transpose of four float4 loads where SSE is available).
inline void gather4(const Vec4f* x, const int* idx, float* px, float* py, float* pz) {
#if defined(__SSE__)
  __m128 r0 = _mm_load_ps(x[idx[0]].data());
  __m128 r1 = _mm_load_ps(x[idx[1]].data());
  __m128 r2 = _mm_load_ps(x[idx[2]].data());
  __m128 r3 = _mm_load_ps(x[idx[3]].data());
  _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
  _mm_store_ps(px, r0);
  _mm_store_ps(py, r1);
  _mm_store_ps(pz, r2);
#else
  for (int k = 0; k < 4; ++k) {
    const Vec4f& q = x[idx[k]];
    px[k] = q[0], py[k] = q[1], pz[k] = q[2];
  }
#endif
}

/// Writes (fx[k], fy[k], fz[k], 0) to forces[dst[k]] for k = 0..3 (the inverse
/// transpose), and its negation to forces[neg[k]] if @p neg is given.
inline void scatter4(const float* fx, const float* fy, const float* fz, Vec4f* forces,
                     const int* dst, const int* neg = nullptr) {
#if defined(__SSE__)
  __m128 r0 = _mm_load_ps(fx);
  __m128 r1 = _mm_load_ps(fy);
  __m128 r2 = _mm_load_ps(fz);
  __m128 r3 = _mm_setzero_ps();
  _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
  _mm_store_ps(forces[dst[0]].data(), r0);
  _mm_store_ps(forces[dst[1]].data(), r1);
  _mm_store_ps(forces[dst[2]].data(), r2);
  _mm_store_ps(forces[dst[3]].data(), r3);
  if (neg) {
    const __m128 z = _mm_setzero_ps();
    _mm_store_ps(forces[neg[0]].data(), _mm_sub_ps(z, r0));
    _mm_store_ps(forces[neg[1]].data(), _mm_sub_ps(z, r1));
    _mm_store_ps(forces[neg[2]].data(), _mm_sub_ps(z, r2));
    _mm_store_ps(forces[neg[3]].data(), _mm_sub_ps(z, r3));
  }
#else
  for (int k = 0; k < 4; ++k) {
    const Vec4f f(fx[k], fy[k], fz[k], 0.0f);
    forces[dst[k]] = f;
    if (neg) forces[neg[k]] = Vec4f::Zero() - f;
  }
#endif
}

/// Element index of batch lane i: lanes past the last element repeat it (computed,
/// then discarded), so the math loops always run kBatch lanes.
inline int lane(int base, int i, int n) { return base + (i < n ? i : n - 1); }

}  // namespace

SIMULCAP_CLOTH_CLONES
void evalStretchSprings(const StretchSprings& springs, const ClothIncidence& incidence,
                        const Vec4f* x, float k, int begin, int end, Vec4f* forces) {
  const float halfK = 0.5f * k;
  const int* list = incidence.freeSprings.data();
  const int* entry = incidence.freeSpringEntry.data();
  alignas(16) int idx[2][4];
  alignas(64) float rest[kBatch];
  alignas(64) float p[6][kBatch];
  alignas(64) float f[3][kBatch];
  for (int base = begin; base < end; base += kBatch) {
    const int n = std::min(kBatch, end - base);
    for (int i = 0; i < kBatch; ++i) rest[i] = springs.restLength[list[lane(base, i, n)]];
    for (int i = 0; i < kBatch; i += 4) {
      for (int c = 0; c < 4; ++c) {
        const int e = list[lane(base, i + c, n)];
        idx[0][c] = springs.v0[e];
        idx[1][c] = springs.v1[e];
      }
      gather4(x, idx[0], p[0] + i, p[1] + i, p[2] + i);
      gather4(x, idx[1], p[3] + i, p[4] + i, p[5] + i);
    }
    for (int i = 0; i < kBatch; ++i) {
      const float dx = p[3][i] - p[0][i], dy = p[4][i] - p[1][i], dz = p[5][i] - p[2][i];
      const float len = std::sqrt(dx * dx + dy * dy + dz * dz);
      const float t = halfK * (1.0f - rest[i] / (len > 1e-12f ? len : 1e-12f));
      f[0][i] = t * dx;
      f[1][i] = t * dy;
      f[2][i] = t * dz;
    }
    const int n4 = n & ~3;
    for (int i = 0; i < n4; i += 4) {
      for (int c = 0; c < 4; ++c) {
        idx[0][c] = entry[2 * (base + i + c)];
        idx[1][c] = entry[2 * (base + i + c) + 1];
      }
      scatter4(f[0] + i, f[1] + i, f[2] + i, forces, idx[0], idx[1]);
    }
    for (int i = n4; i < n; ++i) {
      const Vec4f fi(f[0][i], f[1][i], f[2][i], 0.0f);
      forces[entry[2 * (base + i)]] = fi;
      forces[entry[2 * (base + i) + 1]] = Vec4f::Zero() - fi;
    }
  }
}

SIMULCAP_CLOTH_CLONES
void evalTorsionSprings(const TorsionSprings& hinges, const ClothIncidence& incidence,
                        const Vec4f* x, float k, float w, float leverFloorSq, int begin,
                        int end, Vec4f* forces) {
  const int nh = hinges.size();
  const int* iv[4] = {hinges.v0.data(), hinges.v1.data(), hinges.v2.data(), hinges.v3.data()};
  const int* ie[4];
  for (int j = 0; j < 4; ++j)
    ie[j] = incidence.hingeEntry.data() + static_cast<std::size_t>(j) * nh;
  const float halfK = 0.5f * k;
  // A short last batch reads padded copies (lanes past the end repeat the last element).
  alignas(64) int padVertex[4][kBatch];
  alignas(64) int padEntry[4][kBatch];
  alignas(64) float padAngle[kBatch], padLength[kBatch], padStretch[kBatch];
  alignas(64) float padN1[kBatch], padN2[kBatch];
  alignas(64) float floor1[kBatch], floor2[kBatch];
  // p[3 j + c][i]: coordinate c of hinge vertex j; f likewise for the forces.
  alignas(64) float p[12][kBatch];
  alignas(64) float f[12][kBatch];
  for (int base = begin; base < end; base += kBatch) {
    const int n = std::min(kBatch, end - base);
    const int* vj[4];
    const int* ej[4];
    const float* restAngle = hinges.restAngle.data() + base;
    const float* restLength = hinges.edgeRestLength.data() + base;
    const float* stretch = hinges.edgeStretch.data() + base;
    const float* restN1 = hinges.restNormalSq1.data() + base;
    const float* restN2 = hinges.restNormalSq2.data() + base;
    for (int j = 0; j < 4; ++j) vj[j] = iv[j] + base, ej[j] = ie[j] + base;
    if (n < kBatch) {
      for (int i = 0; i < kBatch; ++i) {
        const int h = lane(base, i, n);
        for (int j = 0; j < 4; ++j) padVertex[j][i] = iv[j][h], padEntry[j][i] = ie[j][h];
        padAngle[i] = hinges.restAngle[h];
        padLength[i] = hinges.edgeRestLength[h];
        padStretch[i] = hinges.edgeStretch[h];
        padN1[i] = hinges.restNormalSq1[h];
        padN2[i] = hinges.restNormalSq2[h];
      }
      for (int j = 0; j < 4; ++j) vj[j] = padVertex[j], ej[j] = padEntry[j];
      restAngle = padAngle, restLength = padLength, stretch = padStretch;
      restN1 = padN1, restN2 = padN2;
    }
    for (int i = 0; i < kBatch; ++i) {  // inverse floors 1 / f (ClothForces.h)
      const float a = leverFloorSq * restN1[i], b = leverFloorSq * restN2[i];
      floor1[i] = 1.0f / (a > 1e-18f ? a : 1e-18f);
      floor2[i] = 1.0f / (b > 1e-18f ? b : 1e-18f);
    }
    for (int i = 0; i < kBatch; i += 4) {
      for (int j = 0; j < 4; ++j)
        gather4(x, vj[j] + i, p[3 * j] + i, p[3 * j + 1] + i, p[3 * j + 2] + i);
    }
    for (int i = 0; i < kBatch; ++i) {
      const float x0 = p[0][i], y0 = p[1][i], z0 = p[2][i];
      const float ex = p[3][i] - x0, ey = p[4][i] - y0, ez = p[5][i] - z0;    // e = x1 - x0
      const float ax = p[6][i] - x0, ay = p[7][i] - y0, az = p[8][i] - z0;    // a = x2 - x0
      const float bx = p[9][i] - x0, by = p[10][i] - y0, bz = p[11][i] - z0;  // b = x3 - x0
      // N1 = e x a, N2 = b x e
      const float n1x = ey * az - ez * ay, n1y = ez * ax - ex * az, n1z = ex * ay - ey * ax;
      const float n2x = by * ez - bz * ey, n2y = bz * ex - bx * ez, n2z = bx * ey - by * ex;
      const float e2raw = ex * ex + ey * ey + ez * ez;
      const float e2 = e2raw > 1e-24f ? e2raw : 1e-24f;
      const float el = std::sqrt(e2);
      const float invEl = 1.0f / el;
      // alpha = atan2((N1 x N2) . e, |e| N1 . N2); (N1 x N2) . e = -|e|^2 (N1 . b), so
      // alpha = atan2(-|e| (N1 . b), N1 . N2) (both arguments divided by |e| > 0).
      const float sinTerm = -el * (n1x * bx + n1y * by + n1z * bz);
      const float cosTerm = n1x * n2x + n1y * n2y + n1z * n2z;
      const float moment = w * wrapAngle(fastAtan2(sinTerm, cosTerm) - restAngle[i]);
      const float n1raw = n1x * n1x + n1y * n1y + n1z * n1z;
      const float n2raw = n2x * n2x + n2y * n2y + n2z * n2z;
      // Lever floor (ClothForces.h): the whole gradient scaled by lambda = min(1, |N1|^2 /
      // f1, |N2|^2 / f2), so a crushed face is no stiffer than 1/gamma^2 times at rest and
      // the hinge stays torque free.
      const float q1 = n1raw * floor1[i], q2 = n2raw * floor2[i];
      const float q = q1 < q2 ? q1 : q2;
      const float lambda = q < 1.0f ? q : 1.0f;
      const float n1sq = n1raw > 1e-18f ? n1raw : 1e-18f;
      const float n2sq = n2raw > 1e-18f ? n2raw : 1e-18f;
      const float inv2 = invEl * invEl;
      const float s2 = (ax * ex + ay * ey + az * ez) * inv2;
      const float s3 = (bx * ex + by * ey + bz * ez) * inv2;
      // F_2 = -M grad_2 = M |e| N1 / |N1|^2, F_3 likewise (one division for both);
      // F_1 = -s2 F_2 - s3 F_3 and F_0 = -(1 - s2) F_2 - (1 - s3) F_3 = -(F_1 + F_2 + F_3).
      const float r = lambda * moment * el / (n1sq * n2sq);
      const float c2 = r * n2sq;
      const float c3 = r * n1sq;
      const float f2x = c2 * n1x, f2y = c2 * n1y, f2z = c2 * n1z;
      const float f3x = c3 * n2x, f3y = c3 * n2y, f3z = c3 * n2z;
      const float f1x = -(s2 * f2x + s3 * f3x);
      const float f1y = -(s2 * f2y + s3 * f3y);
      const float f1z = -(s2 * f2z + s3 * f3z);
      // The edge's stretching spring: t e on x0 and -t e on x1, t = (k/2)(1 - L/l).
      const float t = halfK * stretch[i] * (1.0f - restLength[i] * invEl);
      const float sx = t * ex, sy = t * ey, sz = t * ez;
      f[0][i] = sx - (f1x + f2x + f3x);
      f[1][i] = sy - (f1y + f2y + f3y);
      f[2][i] = sz - (f1z + f2z + f3z);
      f[3][i] = f1x - sx;
      f[4][i] = f1y - sy;
      f[5][i] = f1z - sz;
      f[6][i] = f2x;
      f[7][i] = f2y;
      f[8][i] = f2z;
      f[9][i] = f3x;
      f[10][i] = f3y;
      f[11][i] = f3z;
    }
    const int n4 = n & ~3;
    for (int i = 0; i < n4; i += 4) {
      for (int j = 0; j < 4; ++j)
        scatter4(f[3 * j] + i, f[3 * j + 1] + i, f[3 * j + 2] + i, forces, ej[j] + i);
    }
    for (int i = n4; i < n; ++i) {
      for (int j = 0; j < 4; ++j) {
        forces[ej[j][i]] = Vec4f(f[3 * j][i], f[3 * j + 1][i], f[3 * j + 2][i], 0.0f);
      }
    }
  }
}

SIMULCAP_CLOTH_CLONES
bool integrateVertices(const VertexPassData& d, int begin, int end) {
  const int* __restrict row = d.rowBegin;
  const Vec4f* __restrict forces = d.forces;
  const Vec4f* __restrict x = d.x;
  const Vec4f* __restrict fExt = d.fExt;
  const float* __restrict mass = d.mass;
  const float* __restrict invMassDt = d.invMassDt;
  const float* __restrict dampForce = d.dampForce;
  const float* __restrict keep = d.keep;
  Vec4f* __restrict v = d.v;
  Vec4f* __restrict xOut = d.xOut;
  const Vec4f gravity = d.gravity;
  const float dt = d.dt;
  Vec4f probe = Vec4f::Zero();  // stays 0 unless a NaN or an infinity appears
  for (int i = begin; i < end; ++i) {
    // Four partial sums in a fixed order (entry k goes to sum k mod 4): one running sum
    // would be a long chain of dependent additions.
    Vec4f a0 = fExt[i] + mass[i] * gravity, a1 = Vec4f::Zero(), a2 = Vec4f::Zero(),
          a3 = Vec4f::Zero();
    int k = row[i];
    const int kEnd = row[i + 1];
    for (; k + 3 < kEnd; k += 4) {
      a0 += forces[k];
      a1 += forces[k + 1];
      a2 += forces[k + 2];
      a3 += forces[k + 3];
    }
    if (k < kEnd) a0 += forces[k];
    if (k + 1 < kEnd) a1 += forces[k + 1];
    if (k + 2 < kEnd) a2 += forces[k + 2];
    const Vec4f f = (a0 + a1) + (a2 + a3);
    Vec4f vi = v[i];
    vi = (vi + invMassDt[i] * (f - dampForce[i] * vi)) * keep[i];
    const Vec4f xn = x[i] + dt * vi;
    v[i] = vi;
    xOut[i] = xn;
    probe += 0.0f * xn + 0.0f * vi;
  }
  return probe.allFinite();
}

}  // namespace simulcap
