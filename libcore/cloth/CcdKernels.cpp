#include "cloth/CcdKernels.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "cloth/BodyCollision.h"

namespace simulcap {
namespace {

using Vec3d = Eigen::Vector3d;

/// Iterations of the root search at most (a bisection halves the bracket: 60 take [0, 1]
/// below double resolution; a Newton step shrinks it further).
constexpr int kMaxRootIterations = 60;
/// The root bracket at which the iteration stops (double resolution near t = 1 is 1.1e-16).
constexpr double kRootBracket = 1e-15;
/// Squared segment length below which a segment is taken as a point (m^2; 1e-10 m).
constexpr float kDegenerateSegment2 = 1e-20f;

double cubicAt(const double c[4], double t) { return ((c[3] * t + c[2]) * t + c[1]) * t + c[0]; }

/// Root of the cubic on [lo, hi], where it is monotone and changes sign (or touches 0).
double monotoneRoot(const double c[4], double lo, double hi) {
  // Safeguarded Newton: a Newton step from the current point when it stays inside the
  // bracket, else bisection; the bracket shrinks every iteration. Stops at a bracket of
  // kRootBracket (or an exact zero).
  double flo = cubicAt(c, lo);
  double t = 0.5 * (lo + hi);
  for (int i = 0; i < kMaxRootIterations && hi - lo > kRootBracket; ++i) {
    const double ft = cubicAt(c, t);
    if (ft == 0.0) return t;
    if ((ft < 0.0) == (flo < 0.0)) {
      lo = t, flo = ft;
    } else {
      hi = t;
    }
    const double d = (3.0 * c[3] * t + 2.0 * c[2]) * t + c[1];
    const double tn = d != 0.0 ? t - ft / d : lo;
    t = (tn > lo && tn < hi) ? tn : 0.5 * (lo + hi);
  }
  return t;
}

/// The coplanarity cubic ((e1 x e2) . e3) with e_k(t) = E_k + t D_k, in double.
void coplanarityCubicD(const Vec3d& A, const Vec3d& dA, const Vec3d& B, const Vec3d& dB,
                       const Vec3d& C, const Vec3d& dC, double c[4]) {
  const Vec3d AB = A.cross(B), dAB = dA.cross(B) + A.cross(dB), dAdB = dA.cross(dB);
  c[0] = AB.dot(C);
  c[1] = dAB.dot(C) + AB.dot(dC);
  c[2] = dAdB.dot(C) + dAB.dot(dC);
  c[3] = dAdB.dot(dC);
}

Vec3f lerp(const Vec3f& x0, const Vec3f& x1, double t) {
  return (x0.cast<double>() + t * (x1 - x0).cast<double>()).cast<float>();
}

/// Times t in [0, 1] at which the three edge vectors A, B, C (linear in t from their values
/// at the start, 0, and end, 1, of the step) are coplanar: (A x B) . C = 0.
int coplanarTimes(const Vec3f& a0, const Vec3f& b0, const Vec3f& c0, const Vec3f& a1,
                  const Vec3f& b1, const Vec3f& c1, double roots[3]) {
  double c[4];
  coplanarityCubic(a0, b0, c0, a1, b1, c1, c);
  return cubicRootsInUnitInterval(c[0], c[1], c[2], c[3], roots);
}

}  // namespace

void coplanarityCubic(const Vec3f& A0, const Vec3f& B0, const Vec3f& C0, const Vec3f& A1,
                      const Vec3f& B1, const Vec3f& C1, double c[4]) {
  const Vec3d A = A0.cast<double>(), B = B0.cast<double>(), C = C0.cast<double>();
  const Vec3d dA = (A1 - A0).cast<double>(), dB = (B1 - B0).cast<double>(),
              dC = (C1 - C0).cast<double>();
  coplanarityCubicD(A, dA, B, dB, C, dC, c);
}

int cubicRootsInUnitInterval(double c0, double c1, double c2, double c3, double roots[3]) {
  const double c[4] = {c0, c1, c2, c3};
  // Split [0, 1] at the critical points (roots of c1 + 2 c2 t + 3 c3 t^2).
  double cuts[4] = {0.0, 0.0, 0.0, 0.0};
  int nCuts = 0;
  cuts[nCuts++] = 0.0;
  const double qa = 3.0 * c3, qb = 2.0 * c2, qc = c1;
  double crit[2];
  int nCrit = 0;
  if (qa != 0.0) {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      // Numerically stable quadratic roots.
      const double q = -0.5 * (qb + (qb >= 0.0 ? sq : -sq));
      if (q != 0.0) crit[nCrit++] = q / qa, crit[nCrit++] = qc / q;
      else crit[nCrit++] = 0.0;
    }
  } else if (qb != 0.0) {
    crit[nCrit++] = -qc / qb;
  }
  std::sort(crit, crit + nCrit);
  for (int i = 0; i < nCrit; ++i) {
    if (crit[i] > 0.0 && crit[i] < 1.0) cuts[nCuts++] = crit[i];
  }
  cuts[nCuts++] = 1.0;
  if (c0 == 0.0 && c1 == 0.0 && c2 == 0.0 && c3 == 0.0) return roots[0] = 0.0, 1;
  int n = 0;
  for (int i = 0; i + 1 < nCuts && n < 3; ++i) {
    const double lo = cuts[i], hi = cuts[i + 1];
    const double flo = cubicAt(c, lo), fhi = cubicAt(c, hi);
    double r;
    if (flo == 0.0) {
      r = lo;
    } else if ((flo < 0.0) != (fhi < 0.0) || fhi == 0.0) {
      r = fhi == 0.0 ? hi : monotoneRoot(c, lo, hi);
    } else {
      continue;
    }
    if (n > 0 && r <= roots[n - 1]) continue;  // a root on a cut, counted once
    roots[n++] = r;
  }
  return n;
}

float segmentSegmentClosest(const Vec3f& p, const Vec3f& q, const Vec3f& r, const Vec3f& s,
                            float& a, float& b) {
  const Vec3f d1 = q - p, d2 = s - r, rr = p - r;
  const float aa = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(rr);
  const float tiny = kDegenerateSegment2;
  if (aa <= tiny && e <= tiny) {
    a = b = 0.0f;
  } else if (aa <= tiny) {
    a = 0.0f;
    b = std::clamp(f / e, 0.0f, 1.0f);
  } else {
    const float c = d1.dot(rr);
    if (e <= tiny) {
      b = 0.0f;
      a = std::clamp(-c / aa, 0.0f, 1.0f);
    } else {
      const float bb = d1.dot(d2), denom = aa * e - bb * bb;
      a = denom > 0.0f ? std::clamp((bb * f - c * e) / denom, 0.0f, 1.0f) : 0.0f;
      b = (bb * a + f) / e;
      if (b < 0.0f) {
        b = 0.0f;
        a = std::clamp(-c / aa, 0.0f, 1.0f);
      } else if (b > 1.0f) {
        b = 1.0f;
        a = std::clamp((bb - c) / aa, 0.0f, 1.0f);
      }
    }
  }
  return ((p + a * d1) - (r + b * d2)).squaredNorm();
}

bool vertexTriangleImpact(const Vec3f& p0, const Vec3f& a0, const Vec3f& b0, const Vec3f& c0,
                          const Vec3f& p1, const Vec3f& a1, const Vec3f& b1, const Vec3f& c1,
                          float eta, CcdHit& hit) {
  double roots[3];
  const int n = coplanarTimes(b0 - a0, c0 - a0, p0 - a0, b1 - a1, c1 - a1, p1 - a1, roots);
  for (int i = 0; i < n; ++i) {
    const double t = roots[i];
    const Vec3f p = lerp(p0, p1, t), a = lerp(a0, a1, t), b = lerp(b0, b1, t),
                cc = lerp(c0, c1, t);
    Vec3f w;
    const Vec3f q = closestPointOnTriangle(p, a, b, cc, w);
    if ((q - p).squaredNorm() <= eta * eta) {
      hit.t = t;
      hit.weights = w;
      hit.normal = (b - a).cross(cc - a).normalized();
      return true;
    }
  }
  return false;
}

bool edgeEdgeImpact(const Vec3f& x00, const Vec3f& x10, const Vec3f& x20, const Vec3f& x30,
                    const Vec3f& x01, const Vec3f& x11, const Vec3f& x21, const Vec3f& x31,
                    float eta, CcdHit& hit) {
  double roots[3];
  const int n =
      coplanarTimes(x10 - x00, x30 - x20, x20 - x00, x11 - x01, x31 - x21, x21 - x01, roots);
  for (int i = 0; i < n; ++i) {
    const double t = roots[i];
    const Vec3f p = lerp(x00, x01, t), q = lerp(x10, x11, t), r = lerp(x20, x21, t),
                s = lerp(x30, x31, t);
    float a, b;
    if (segmentSegmentClosest(p, q, r, s, a, b) <= eta * eta) {
      hit.t = t;
      hit.weights = Vec3f(a, b, 0.0f);
      const Vec3f d = (r + b * (s - r)) - (p + a * (q - p));
      const Vec3f crossN = (q - p).cross(s - r);
      hit.normal = d.squaredNorm() > kMinContactDirection2 ? d.normalized() : crossN.normalized();
      return true;
    }
  }
  return false;
}

}  // namespace simulcap
