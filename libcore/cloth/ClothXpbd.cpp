#include "cloth/ClothXpbd.h"

#include "cloth/ClothParallel.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "base/Error.h"
#include "cloth/ClothForces.h"
#include "cloth/ClothSimd.h"

// The constraint kernels are compiled for AVX-512, AVX2 and the SSE2 baseline
// (SIMULCAP_CLOTH_CLONES, ClothSimd.h).

namespace simulcap {

// --- Kernels ----------------------------------------------------------------------------
//
// Each projects the constraints at positions [begin, end) of one colour. The constraints
// of a colour share no vertex, so a batch gathers its vertices' positions into local SoA
// arrays, one branch-free loop of fixed length does the math for the whole batch
// (vectorised), and the new positions are written back: exactly what a serial loop over
// the constraints would compute.
namespace xpbd_detail {

using cloth_simd::kBatch;
using cloth_simd::lane;

/// One distance constraint C = l - L between (x0, y0, z0) and (x1, y1, z1) with inverse
/// masses w0, w1 and compliance alpha~ (already divided by h^2): updates the two
/// corrections d0, d1 (x += w grad C d_lambda, grad_0 C = -e / l, grad_1 C = e / l) and
/// lambda. Coincident ends (e = 0) get no correction.
inline void projectDistance(float x0, float y0, float z0, float x1, float y1, float z1, float w0,
                            float w1, float rest, float alphaTilde, float& lam, float* d0x,
                            float* d0y, float* d0z, float* d1x, float* d1y, float* d1z) {
  const float ex = x1 - x0, ey = y1 - y0, ez = z1 - z0;
  const float l2raw = ex * ex + ey * ey + ez * ez;
  const float l = std::sqrt(l2raw > 1e-24f ? l2raw : 1e-24f);
  const float dl = (-(l - rest) - alphaTilde * lam) / (w0 + w1 + alphaTilde);
  lam += dl;
  const float s = dl / l;
  const float s0 = w0 * s, s1 = w1 * s;
  *d0x -= s0 * ex, *d0y -= s0 * ey, *d0z -= s0 * ez;
  *d1x += s1 * ex, *d1y += s1 * ey, *d1z += s1 * ez;
}

/// The stretch constraints at positions [begin, end) of one colour (only springs on no
/// hinge's edge when the hinges carry theirs). The positions are xp + dx: the predicted
/// positions (w lane: the inverse mass) and the corrections so far, which accumulate in dx.
SIMULCAP_CLOTH_CLONES
void projectDistances(const int* v0, const int* v1, const float* rest, float* lambda, int begin,
                      int end, float alphaTilde, const Vec4f* xp, Vec4f* dx) {
  alignas(64) int idx[2][kBatch];
  alignas(64) float p[8][kBatch];  // predicted positions of both ends, inverse masses
  alignas(64) float d[8][kBatch];  // their corrections
  alignas(64) float len0[kBatch], lam[kBatch];
  for (int base = begin; base < end; base += kBatch) {
    const int n = std::min(kBatch, end - base);
    for (int i = 0; i < kBatch; ++i) {
      const int c = lane(base, i, n);
      idx[0][i] = v0[c];
      idx[1][i] = v1[c];
      len0[i] = rest[c];
      lam[i] = lambda ? lambda[c] : 0.0f;
    }
    cloth_simd::gatherBatch(xp, idx, p);
    cloth_simd::gatherBatch(dx, idx, d);
    for (int i = 0; i < kBatch; ++i) {
      projectDistance(p[0][i] + d[0][i], p[1][i] + d[1][i], p[2][i] + d[2][i], p[4][i] + d[4][i],
                      p[5][i] + d[5][i], p[6][i] + d[6][i], p[3][i], p[7][i], len0[i], alphaTilde,
                      lam[i], &d[0][i], &d[1][i], &d[2][i], &d[4][i], &d[5][i], &d[6][i]);
    }
    cloth_simd::scatter(d[0], d[1], d[2], dx, idx[0], n);
    cloth_simd::scatter(d[4], d[5], d[6], dx, idx[1], n);
    if (lambda) {
      for (int i = 0; i < n; ++i) lambda[base + i] = lam[i];
    }
  }
}

/// The hinges at positions [begin, end) of one colour, each first with the stretch
/// constraint on its own edge (x0, x1) where edgeOn[h] = 1 (same vertices, gathered once),
/// then the dihedral constraint C = wrap(alpha - alpha0) (ClothForces.h: the signed angle
/// and the Bridson et al. 2003 gradient, with its clamps for collapsed faces). Positions
/// xp + dx as above.
SIMULCAP_CLOTH_CLONES
void projectHinges(const int* const* v, const float* restAngle, const float* edgeRest,
                   const float* edgeOn, float* lambdaH, float* lambdaS, int begin, int end,
                   float alphaH, float alphaS, const Vec4f* xp, Vec4f* dx) {
  alignas(64) int idx[4][kBatch];
  alignas(64) float p[16][kBatch];  // p[4 j + c]: lane c of hinge vertex j (c = 3: 1/m)
  alignas(64) float d[16][kBatch];  // its correction
  alignas(64) float angle0[kBatch], len0[kBatch], on[kBatch], lamH[kBatch], lamS[kBatch];
  for (int base = begin; base < end; base += kBatch) {
    const int n = std::min(kBatch, end - base);
    for (int i = 0; i < kBatch; ++i) {
      const int c = lane(base, i, n);
      for (int j = 0; j < 4; ++j) idx[j][i] = v[j][c];
      angle0[i] = restAngle[c];
      len0[i] = edgeRest[c];
      on[i] = edgeOn[c];
      lamH[i] = lambdaH ? lambdaH[c] : 0.0f;
      lamS[i] = lambdaS ? lambdaS[c] : 0.0f;
    }
    cloth_simd::gatherBatch(xp, idx, p);
    cloth_simd::gatherBatch(dx, idx, d);
    for (int i = 0; i < kBatch; ++i) {
      const float w0 = p[3][i], w1 = p[7][i], w2 = p[11][i], w3 = p[15][i];
      // The edge's stretch constraint (its inverse masses times on: 0 = no spring).
      projectDistance(p[0][i] + d[0][i], p[1][i] + d[1][i], p[2][i] + d[2][i], p[4][i] + d[4][i],
                      p[5][i] + d[5][i], p[6][i] + d[6][i], on[i] * w0, on[i] * w1, len0[i], alphaS,
                      lamS[i], &d[0][i], &d[1][i], &d[2][i], &d[4][i], &d[5][i], &d[6][i]);
      const float x0 = p[0][i] + d[0][i], y0 = p[1][i] + d[1][i], z0 = p[2][i] + d[2][i];
      // e = x1 - x0, a = x2 - x0, b = x3 - x0
      const float ex = (p[4][i] + d[4][i]) - x0, ey = (p[5][i] + d[5][i]) - y0,
                  ez = (p[6][i] + d[6][i]) - z0;
      const float ax = (p[8][i] + d[8][i]) - x0, ay = (p[9][i] + d[9][i]) - y0,
                  az = (p[10][i] + d[10][i]) - z0;
      const float bx = (p[12][i] + d[12][i]) - x0, by = (p[13][i] + d[13][i]) - y0,
                  bz = (p[14][i] + d[14][i]) - z0;
      const HingeLane h = hingeLane(ex, ey, ez, ax, ay, az, bx, by, bz);
      const float c = wrapAngle(h.alpha - angle0[i]);
      // grad_2 = r2 N1, grad_3 = r3 N2, grad_1 = -(s2 grad_2 + s3 grad_3),
      // grad_0 = -(grad_1 + grad_2 + grad_3) (ClothForces.h).
      float r2, r3;
      hingeWingFactors(h, r2, r3);
      const float g2x = r2 * h.n1x, g2y = r2 * h.n1y, g2z = r2 * h.n1z;
      const float g3x = r3 * h.n2x, g3y = r3 * h.n2y, g3z = r3 * h.n2z;
      const float g1x = -(h.s2 * g2x + h.s3 * g3x), g1y = -(h.s2 * g2y + h.s3 * g3y),
                  g1z = -(h.s2 * g2z + h.s3 * g3z);
      const float g0x = -(g1x + g2x + g3x), g0y = -(g1y + g2y + g3y), g0z = -(g1z + g2z + g3z);
      const float denom = w0 * (g0x * g0x + g0y * g0y + g0z * g0z) +
                          w1 * (g1x * g1x + g1y * g1y + g1z * g1z) +
                          w2 * (g2x * g2x + g2y * g2y + g2z * g2z) +
                          w3 * (g3x * g3x + g3y * g3y + g3z * g3z) + alphaH;
      const float dl = (-c - alphaH * lamH[i]) / denom;
      lamH[i] += dl;
      const float q0 = w0 * dl, q1 = w1 * dl, q2 = w2 * dl, q3 = w3 * dl;
      d[0][i] += q0 * g0x;
      d[1][i] += q0 * g0y;
      d[2][i] += q0 * g0z;
      d[4][i] += q1 * g1x;
      d[5][i] += q1 * g1y;
      d[6][i] += q1 * g1z;
      d[8][i] += q2 * g2x;
      d[9][i] += q2 * g2y;
      d[10][i] += q2 * g2z;
      d[12][i] += q3 * g3x;
      d[13][i] += q3 * g3y;
      d[14][i] += q3 * g3z;
    }
    for (int j = 0; j < 4; ++j)
      cloth_simd::scatter(d[4 * j], d[4 * j + 1], d[4 * j + 2], dx, idx[j], n);
    if (lambdaH) {
      for (int i = 0; i < n; ++i) lambdaH[base + i] = lamH[i];
    }
    if (lambdaS) {
      for (int i = 0; i < n; ++i) lambdaS[base + i] = lamS[i];
    }
  }
}

}  // namespace xpbd_detail

namespace {

using cloth_parallel::forParts;
using cloth_parallel::partBegin;

/// Constraints (or vertices) below which a part is not worth a thread.
constexpr int kMinPerPart = 256;

int partsFor(int count, int threads) { return std::max(1, std::min(threads, count / kMinPerPart)); }

}  // namespace

// --- Colouring --------------------------------------------------------------------------

XpbdColouring colourConstraints(int vertexCount,
                                const std::vector<const std::vector<int>*>& vertexLists) {
  XpbdColouring out;
  if (vertexLists.empty()) return out;
  const int count = static_cast<int>(vertexLists[0]->size());
  const int arity = static_cast<int>(vertexLists.size());
  // colours[v]: the colours already used at vertex v (few: about its valence).
  std::vector<std::vector<int>> colours(vertexCount);
  std::vector<int> colourOf(count);
  std::vector<char> taken;
  int colourCount = 0;
  for (int c = 0; c < count; ++c) {
    taken.assign(colourCount + 1, 0);
    for (int s = 0; s < arity; ++s) {
      for (int k : colours[(*vertexLists[s])[c]]) taken[k] = 1;
    }
    int k = 0;
    while (taken[k]) ++k;
    colourOf[c] = k;
    colourCount = std::max(colourCount, k + 1);
    for (int s = 0; s < arity; ++s) colours[(*vertexLists[s])[c]].push_back(k);
  }
  // Counting sort by colour, index order within a colour.
  out.colourBegin.assign(colourCount + 1, 0);
  for (int c = 0; c < count; ++c) ++out.colourBegin[colourOf[c] + 1];
  for (int k = 0; k < colourCount; ++k) out.colourBegin[k + 1] += out.colourBegin[k];
  out.order.resize(count);
  std::vector<int> next(out.colourBegin.begin(), out.colourBegin.end() - 1);
  for (int c = 0; c < count; ++c) out.order[next[colourOf[c]]++] = c;
  return out;
}

// --- Stepper ----------------------------------------------------------------------------

XpbdClothStepper::XpbdClothStepper(const ClothModel& model, const ClothParams& params)
    : vertexCount_(model.vertexCount()) {
  if (std::string problem = params.validate(); !problem.empty()) {
    throw UsageError("cloth parameters: " + problem);
  }
  setSubsteps(params.xpbdSubsteps);
  setIterations(params.xpbdIterations);
  dampingMode_ = params.dampingMode;
  damping_ = params.damping;
  vertexMassRef_ = params.vertexMassKg;
  const int n = vertexCount_;

  // Zero stiffness = infinite compliance: such constraints never act and are left out.
  // With both kinds, every hinge carries the stretch constraint on its own edge (projected
  // just before it, on the same gathered vertices), and only the remaining (boundary)
  // springs form their own colours.
  const StretchSprings& springs = model.stretchSprings();
  const TorsionSprings& hinges = model.torsionSprings();
  const bool useSprings = params.stretchK > 0.0f && springs.size() > 0;
  const bool useHinges = params.torsionW > 0.0f && hinges.size() > 0;
  if (useSprings) stretchCompliance_ = 2.0f / params.stretchK;
  if (useHinges) torsionCompliance_ = 1.0f / params.torsionW;
  hingesCarryEdgeSprings_ = useSprings && useHinges;
  if (useSprings) {
    std::vector<int> list;  // the springs coloured on their own
    if (hingesCarryEdgeSprings_) {
      list = model.incidence().freeSprings;
    } else {
      list.resize(springs.size());
      for (int e = 0; e < springs.size(); ++e) list[e] = e;
    }
    std::vector<int> a(list.size()), b(list.size());
    for (std::size_t q = 0; q < list.size(); ++q)
      a[q] = springs.v0[list[q]], b[q] = springs.v1[list[q]];
    springColours_ = colourConstraints(n, {&a, &b});
    for (int& e : springColours_.order) e = list[e];  // back to spring indices
    const int m = springColours_.size();
    sV0_.resize(m), sV1_.resize(m), sRest_.resize(m);
    for (int q = 0; q < m; ++q) {
      const int e = springColours_.order[q];
      sV0_[q] = springs.v0[e], sV1_[q] = springs.v1[e], sRest_[q] = springs.restLength[e];
    }
  }
  if (useHinges) {
    hingeColours_ = colourConstraints(n, {&hinges.v0, &hinges.v1, &hinges.v2, &hinges.v3});
    const int m = hingeColours_.size();
    const std::vector<int>* src[4] = {&hinges.v0, &hinges.v1, &hinges.v2, &hinges.v3};
    for (int j = 0; j < 4; ++j) hV_[j].resize(m);
    hRest_.resize(m);
    hEdgeRest_.assign(m, 0.0f);
    hEdgeOn_.assign(m, 0.0f);
    for (int q = 0; q < m; ++q) {
      const int c = hingeColours_.order[q];
      for (int j = 0; j < 4; ++j) hV_[j][q] = (*src[j])[c];
      hRest_[q] = hinges.restAngle[c];
      if (hingesCarryEdgeSprings_ && hinges.edgeSpring[c] >= 0) {
        hEdgeRest_[q] = springs.restLength[hinges.edgeSpring[c]];
        hEdgeOn_[q] = 1.0f;
      }
    }
  }
  xStart_.assign(n, Vec4f::Zero());
  xPred_.assign(n, Vec4f::Zero());
  dx_.assign(n, Vec4f::Zero());
}

void XpbdClothStepper::setSubsteps(int substeps) {
  if (substeps < 1) {
    throw std::invalid_argument("XpbdClothStepper: substeps must be >= 1, got " +
                                std::to_string(substeps));
  }
  substeps_ = substeps;
}

void XpbdClothStepper::setIterations(int iterations) {
  if (iterations < 1) {
    throw std::invalid_argument("XpbdClothStepper: iterations must be >= 1, got " +
                                std::to_string(iterations));
  }
  iterations_ = iterations;
}

std::vector<float> XpbdClothStepper::inverseMasses(const ClothModel& model,
                                                   const std::vector<char>& pinned) {
  const int n = model.vertexCount();
  if (!pinned.empty() && static_cast<int>(pinned.size()) != n) {
    throw std::invalid_argument(
        "XpbdClothStepper::inverseMasses: " + std::to_string(pinned.size()) + " pin flags for " +
        std::to_string(n) + " vertices");
  }
  std::vector<float> w(n);
  for (int i = 0; i < n; ++i) {
    w[i] = (!pinned.empty() && pinned[i]) ? 0.0f : 1.0f / model.masses()[i];
  }
  return w;
}

double XpbdClothStepper::dampingRate(float dt) const {
  switch (dampingMode_) {
    case DampingMode::kForce:
      return double(damping_) / vertexMassRef_;  // F = -c (m_i / m_ref) v
    case DampingMode::kLinear:
      return damping_;  // v *= 1 - c dt per step
    case DampingMode::kPerStep:
      return -std::log(1.0 - double(damping_)) / dt;  // v *= 1 - c per step
  }
  return 0.0;
}

void XpbdClothStepper::beginStep(const ClothState& state, float dt,
                                 const std::vector<float>& invMass) {
  const int n = vertexCount_;
  if (state.size() != n || static_cast<int>(state.v.size()) != n ||
      static_cast<int>(state.fExt.size()) != n || static_cast<int>(invMass.size()) != n) {
    throw std::invalid_argument(
        "XpbdClothStepper::step: state (x " + std::to_string(state.x.size()) + ", v " +
        std::to_string(state.v.size()) + ", F_m " + std::to_string(state.fExt.size()) +
        ") or inverse masses (" + std::to_string(invMass.size()) + ") do not match the " +
        std::to_string(n) + " vertices");
  }
  if (!(dt > 0.0f) || !std::isfinite(dt)) {
    throw std::invalid_argument("XpbdClothStepper::step: dt must be > 0, got " +
                                std::to_string(dt));
  }
  invMass_ = invMass.data();
  substepsThisStep_ = substeps_;
  h_ = dt / static_cast<float>(substepsThisStep_);
  keep_ = static_cast<float>(1.0 / (1.0 + double(h_) * dampingRate(dt)));
  threads_ = tbb::this_task_arena::max_concurrency();
  parts_ = partsFor(n, threads_);
  partOk_.assign(parts_, 1);
  failedSubstep_ = -1;
  failedOnInput_ = false;
  if (iterations_ > 1) {
    springLambda_.resize(sV0_.size());
    hingeLambda_.resize(hRest_.size());
    edgeLambda_.resize(hRest_.size());
  }
}

bool XpbdClothStepper::predict(ClothState& state, const Vec4f& gravity, bool checkInput) {
  const int n = vertexCount_;
  const float h = h_, keep = keep_;
  const Vec4f g(gravity[0], gravity[1], gravity[2], 0.0f);
  const float* __restrict w = invMass_;
  const Vec4f* __restrict x = state.x.data();
  Vec4f* __restrict v = state.v.data();
  const Vec4f* __restrict f = state.fExt.data();
  Vec4f* __restrict xs = xStart_.data();
  Vec4f* __restrict xp = xPred_.data();
  Vec4f* __restrict dx = dx_.data();
  char* ok = partOk_.data();
  forParts(parts_, [&](int part) {
    const int i0 = partBegin(n, part, parts_), i1 = partBegin(n, part + 1, parts_);
    Vec4f probe = Vec4f::Zero();  // stays 0 unless a NaN or an infinity came in
    for (int i = i0; i < i1; ++i) {
      const Vec4f xi = x[i];
      Vec4f vi = v[i];
      if (checkInput) probe += 0.0f * xi + 0.0f * vi + 0.0f * f[i];
      if (w[i] > 0.0f) vi = (vi + h * (g + w[i] * f[i])) * keep;
      xs[i] = xi;
      v[i] = vi;
      Vec4f xn = xi + h * vi;
      xn[3] = w[i];  // the kernels gather the inverse mass with the position
      xp[i] = xn;
      dx[i] = Vec4f::Zero();
    }
    ok[part] = probe.allFinite() ? 1 : 0;
  });
  return std::find(partOk_.begin(), partOk_.end(), 0) == partOk_.end();
}

void XpbdClothStepper::solve(ClothState& state, bool compose) {
  const Vec4f* xp = xPred_.data();
  Vec4f* dx = dx_.data();
  // alpha~ = alpha / h^2, times 1 + h lambda for the implicit damping (see the header).
  const float scale = 1.0f / (h_ * h_ * keep_);
  const float alphaS = stretchCompliance_ * scale, alphaH = torsionCompliance_ * scale;
  // Hinges without edge springs run the spring step with zero weights; any alpha~ > 0
  // keeps its (unused) d_lambda finite.
  const float alphaE = hingesCarryEdgeSprings_ ? alphaS : 1.0f;
  const bool accumulate = iterations_ > 1;
  float* lamS = accumulate ? springLambda_.data() : nullptr;
  float* lamH = accumulate ? hingeLambda_.data() : nullptr;
  float* lamE = accumulate ? edgeLambda_.data() : nullptr;
  if (accumulate) {
    std::fill(springLambda_.begin(), springLambda_.end(), 0.0f);
    std::fill(hingeLambda_.begin(), hingeLambda_.end(), 0.0f);
    std::fill(edgeLambda_.begin(), edgeLambda_.end(), 0.0f);
  }
  const int* hv[4] = {hV_[0].data(), hV_[1].data(), hV_[2].data(), hV_[3].data()};
  for (int it = 0; it < iterations_; ++it) {
    for (int k = 0; k < springColours_.colourCount(); ++k) {
      const int b = springColours_.colourBegin[k], e = springColours_.colourBegin[k + 1];
      const int parts = partsFor(e - b, threads_);
      forParts(parts, [&](int part) {
        const int p0 = b + partBegin(e - b, part, parts);
        const int p1 = b + partBegin(e - b, part + 1, parts);
        xpbd_detail::projectDistances(sV0_.data(), sV1_.data(), sRest_.data(), lamS, p0, p1, alphaS,
                                      xp, dx);
      });
    }
    for (int k = 0; k < hingeColours_.colourCount(); ++k) {
      const int b = hingeColours_.colourBegin[k], e = hingeColours_.colourBegin[k + 1];
      const int parts = partsFor(e - b, threads_);
      forParts(parts, [&](int part) {
        const int p0 = b + partBegin(e - b, part, parts);
        const int p1 = b + partBegin(e - b, part + 1, parts);
        xpbd_detail::projectHinges(hv, hRest_.data(), hEdgeRest_.data(), hEdgeOn_.data(), lamH,
                                   lamE, p0, p1, alphaH, alphaE, xp, dx);
      });
    }
  }
  if (!compose) return;
  // The solved positions, for the hooks.
  const int n = vertexCount_;
  Vec4f* x = state.x.data();
  forParts(parts_, [&](int part) {
    const int i0 = partBegin(n, part, parts_), i1 = partBegin(n, part + 1, parts_);
    for (int i = i0; i < i1; ++i) {
      Vec4f xi = xp[i] + dx[i];
      xi[3] = 0.0f;
      x[i] = xi;
    }
  });
}

bool XpbdClothStepper::updateVelocities(ClothState& state, bool compose) {
  const int n = vertexCount_;
  const float h = h_;
  const float* __restrict w = invMass_;
  Vec4f* __restrict x = state.x.data();
  Vec4f* __restrict v = state.v.data();
  const Vec4f* __restrict xp = xPred_.data();
  const Vec4f* __restrict dx = dx_.data();
  char* ok = partOk_.data();
  forParts(parts_, [&](int part) {
    const int i0 = partBegin(n, part, parts_), i1 = partBegin(n, part + 1, parts_);
    Vec4f probe = Vec4f::Zero();
    for (int i = i0; i < i1; ++i) {
      Vec4f xi = xp[i] + dx[i];  // x~ + dx, what solve() composed
      xi[3] = 0.0f;
      if (compose) x[i] = xi;
      // v = (x - x_start) / h = v~ + (x - x~) / h, from the accumulated correction dx (not
      // from x - x~, which would carry the rounding of positions far from the origin
      // into the velocity, amplified by 1/h) plus whatever a hook moved x by since it was
      // composed (0 without hooks).
      if (w[i] > 0.0f) v[i] += (dx[i] + (x[i] - xi)) / h;
      probe += 0.0f * x[i] + 0.0f * v[i];
    }
    ok[part] = probe.allFinite() ? 1 : 0;
  });
  return std::find(partOk_.begin(), partOk_.end(), 0) == partOk_.end();
}

}  // namespace simulcap
