#include "cloth/ClothKernels.h"

#include <algorithm>
#include <cmath>

#include "cloth/ClothForces.h"
#include "cloth/ClothSimd.h"

// The three kernels are compiled for AVX-512, AVX2 and the SSE2 baseline and the loader
// picks the widest the CPU has (SIMULCAP_CLOTH_CLONES, ClothSimd.h).

namespace simulcap {

using cloth_simd::gather4;
using cloth_simd::kBatch;
using cloth_simd::lane;
using cloth_simd::scatter;
using cloth_simd::scatter4;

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
      const HingeLane h = hingeLane(ex, ey, ez, p[6][i] - x0, p[7][i] - y0, p[8][i] - z0,
                                    p[9][i] - x0, p[10][i] - y0, p[11][i] - z0);
      const float moment = w * wrapAngle(h.alpha - restAngle[i]);
      // Lever floor (ClothForces.h): the whole gradient scaled by lambda = min(1, |N1|^2 /
      // f1, |N2|^2 / f2), so a crushed face is no stiffer than 1/gamma^2 times at rest and
      // the hinge stays torque free.
      const float q1 = h.n1sq * floor1[i], q2 = h.n2sq * floor2[i];
      const float q = q1 < q2 ? q1 : q2;
      const float lambda = q < 1.0f ? q : 1.0f;
      // F_k = -lambda M grad_k: F_2 = lambda M |e| N1 / |N1|^2 = c2 N1, F_3 = c3 N2 (one
      // division for both; |N|^2 clamped at 1e-18 so that the product stays a normal
      // float, harmless under the floor, which scales such a face's force to nothing),
      // F_1 = -(s2 F_2 + s3 F_3), F_0 = -(F_1 + F_2 + F_3).
      const float n1sq = h.n1sq > 1e-18f ? h.n1sq : 1e-18f;
      const float n2sq = h.n2sq > 1e-18f ? h.n2sq : 1e-18f;
      const float r = lambda * moment * h.el / (n1sq * n2sq);
      const float c2 = r * n2sq, c3 = r * n1sq;
      const float f2x = c2 * h.n1x, f2y = c2 * h.n1y, f2z = c2 * h.n1z;
      const float f3x = c3 * h.n2x, f3y = c3 * h.n2y, f3z = c3 * h.n2z;
      const float f1x = -(h.s2 * f2x + h.s3 * f3x);
      const float f1y = -(h.s2 * f2y + h.s3 * f3y);
      const float f1z = -(h.s2 * f2z + h.s3 * f3z);
      // The edge's stretching spring: t e on x0 and -t e on x1, t = (k/2)(1 - L/l).
      const float t = halfK * stretch[i] * (1.0f - restLength[i] * h.invEl);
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
    for (int j = 0; j < 4; ++j) scatter(f[3 * j], f[3 * j + 1], f[3 * j + 2], forces, ej[j], n);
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
