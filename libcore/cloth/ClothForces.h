#pragma once
/// @file ClothForces.h
/// @brief The paper's internal cloth forces as stateless functions (Sec. 4.2.1): the
/// stretching spring on every edge and the torsion spring on every interior edge. These
/// scalar forms are the reference for setup, energies and tests; ClothKernels.h evaluates
/// the same formulas on flat arrays in the per-step loops.
///
/// Units: metres, kilograms, seconds; forces in N, moments in N m, angles in radians.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "mesh/TriMesh.h"

namespace simulcap {

inline constexpr float kClothPi = 3.14159265358979323846f;

// --- Stretching spring ------------------------------------------------------------------
//
// Paper, Sec. 4.2.1: "The stretching force F_s on the two vertices of stretching spring
// are equal and can be calculated as F_s = k * dx, where k is the stiffness of the
// stretching spring and dx is the half of length difference between current length and
// rest length of the stretching spring."
//
//   l = |x_j - x_i|,  dx = (l - L) / 2,  e_ij = (x_j - x_i) / l
//   F_i = +k dx e_ij,  F_j = -k dx e_ij        (a stretched spring pulls its ends together)
//
// The potential is E = (k/4) (l - L)^2 (so that F_i = -dE/dx_i); the stiffness between the
// two ends is k/2, so two free masses m oscillate with omega^2 = k / m.

/// @brief dx of the paper: half the difference of current and rest length (m).
inline float stretchDx(float length, float restLength) { return 0.5f * (length - restLength); }

/// @brief The kernels' per-spring factor t = (k/2)(1 - L/l): F_i = t (x_j - x_i), F_j = -F_i.
/// Lengths below 1e-12 m are clamped (coincident ends give a zero force, not NaN).
inline float stretchFactor(float length, float restLength, float k) {
  return 0.5f * k * (1.0f - restLength / std::max(length, 1e-12f));
}

/// @brief Force on the first end x_i of a spring of rest length @p restLength.
inline Vec3f stretchForce(const Vec3f& xi, const Vec3f& xj, float restLength, float k) {
  const Vec3f d = xj - xi;
  return stretchFactor(d.norm(), restLength, k) * d;
}

/// @brief Potential E = (k/4)(l - L)^2 of one spring (J).
inline double stretchEnergy(double length, double restLength, double k) {
  const double d = length - restLength;
  return 0.25 * k * d * d;
}

// --- Torsion spring (dihedral angle) ----------------------------------------------------
//
// Paper, Sec. 4.2.1: "The moment of torsion spring is defined as M = w * d_alpha, where w
// is the torsion coefficient and d_alpha is the angle difference between current angle and
// rest angle of the torsion spring. The angle of the torsion spring was calculated by the
// angle between the normal vectors of the two connected triangles."
//
// Hinge layout: the shared edge (x0, x1), wing x2 on the face (x0, x1, x2) and wing x3 on
// the face (x1, x0, x3); both faces are counter-clockwise seen from outside, so the first
// traverses the edge x0 -> x1 and the second x1 -> x0.
//
//   e  = x1 - x0
//   N1 = e x (x2 - x0)                 (normal of face 1, |N1| = 2 A1)
//   N2 = (x3 - x0) x e                 (normal of face 2, |N2| = 2 A2)
//   alpha = atan2((N1 x N2) . e, |e| (N1 . N2))        in (-pi, pi]
//
// alpha is SIGNED: 0 when flat, > 0 when the hinge is convex (the wings bend away from the
// side the normals point to, as everywhere on the outside of a sphere), < 0 when concave.
// An unsigned acos(n1 . n2) cannot tell a 60 degree fold from a -60 degree one, so a
// non-flat garment would be pushed towards the mirrored fold.
//
// Forces: the moment M = w d_alpha, d_alpha = wrap(alpha - alpha0) to (-pi, pi], acts on
// the four vertices through the gradient of the angle (virtual work; E = w d_alpha^2 / 2):
//
//   F_k = -w d_alpha grad_k alpha
//
// with the dihedral-angle gradient of Bridson, Marino and Fedkiw 2003, "Simulation of
// clothing with folds and wrinkles" (SCA), Sec. 4 (their bending modes u_1..u_4 scaled by
// the edge length, which makes them the exact gradient):
//
//   grad_2 = -|e| N1 / |N1|^2          (= -n1 / h1, h1 the height of x2 over the edge)
//   grad_3 = -|e| N2 / |N2|^2
//   grad_0 = -(1 - s2) grad_2 - (1 - s3) grad_3,   s_k = (x_k - x0) . e / |e|^2
//   grad_1 = -s2 grad_2 - s3 grad_3
//
// These stay finite at a flat rest. The paper computes the torsion forces "according to
// the bending constraints projection method in [Mueller et al. 2007]"; that projection
// differentiates acos(n1 . n2), whose derivative 1/sqrt(1 - d^2) is 0/0 at d = 1 (a flat
// hinge, the rest state of most cloth), so it is not used. We keep the paper's
// magnitude M = w d_alpha, not Bridson's |e|^2 / (|N1| + |N2|) sin(theta/2) scaling. The
// gradients sum to zero and are rotation invariant, so a hinge conserves linear and
// angular momentum. Collapsed faces (|N|^2 < 1e-24) are clamped instead of dividing by 0.
//
// Numerical guard (a documented deviation): |grad_2| = 1/h1 grows without bound as face 1
// collapses (h1 -> 0), and with it the hinge's stiffness w/h1^2, so a triangle crushed in
// an armpit by the body's motion makes explicit integration explode within a few steps at
// the paper's dt. The kernels therefore scale the whole gradient by one factor
//
//   lambda = min(1, |N1|^2 / f1, |N2|^2 / f2),   f_k = gamma^2 |N_k,rest|^2
//
// (gamma = cloth.torsion_lever_floor, 1 by default): F_k = -w d_alpha lambda grad_k alpha.
// Then |F_2| <= w |d_alpha| |e| |N1| / f1 <= w |d_alpha| / (gamma h1_rest): no face is ever
// stiffer than 1/gamma^2 times at rest, and on a face crushed to a sliver the force fades
// out with its normal (whose direction is noise by then). Wherever both faces are at least
// gamma^2 their rest size (lambda = 1) the forces are exactly the gradient above; elsewhere
// they are a positive multiple of it, so they still sum to zero and, the gradient being
// rotation invariant, exert no net torque: a floored hinge conserves linear and angular
// momentum. (Flooring each face's |N|^2 separately, the first version, scaled only the
// crushed wing and left a net torque.)

/// @brief atan2 without libm: Abramowitz and Stegun 4.4.49 (a degree-17 odd polynomial on
/// [0, 1], |error| <= 2e-8 rad, below float rounding) with octant reduction. Branch free,
/// so the per-hinge loops vectorise. fastAtan2(0, 0) = 0.
inline float fastAtan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float mx = ax > ay ? ax : ay;
  const float mn = ax > ay ? ay : ax;
  const float a = mn / (mx > 1e-30f ? mx : 1e-30f);
  const float s = a * a;
  float p = 0.0028662257f;
  p = p * s - 0.0161657367f;
  p = p * s + 0.0429096138f;
  p = p * s - 0.0752896400f;
  p = p * s + 0.1065626393f;
  p = p * s - 0.1420889944f;
  p = p * s + 0.1999355085f;
  p = p * s - 0.3333314528f;
  p = p * s + 1.0f;
  float r = p * a;
  r = ay > ax ? 0.5f * kClothPi - r : r;
  r = x < 0.0f ? kClothPi - r : r;
  return y < 0.0f ? -r : r;
}

/// @brief Wraps an angle difference in [-2 pi, 2 pi] to [-pi, pi].
inline float wrapAngle(float d) {
  d = d > kClothPi ? d - 2.0f * kClothPi : d;
  return d < -kClothPi ? d + 2.0f * kClothPi : d;
}

/// @brief One hinge on scalar lanes: the geometry that the per-hinge loops (ClothKernels.cpp,
/// the XPBD constraint in ClothXpbd.cpp) and the reference gradient below share, written
/// once. In: the edge e = x1 - x0 and the wings a = x2 - x0, b = x3 - x0. Out: N1 = e x a,
/// N2 = b x e, their squared norms, |e| and 1/|e| (|e|^2 at least 1e-24), the signed angle
/// alpha = atan2(-|e| (N1 . b), N1 . N2) (the definition above: (N1 x N2) . e = -|e|^2
/// (N1 . b), both arguments divided by |e| > 0), and s2, s3 of the gradient:
///   grad_2 = -|e| N1 / |N1|^2,  grad_3 = -|e| N2 / |N2|^2,
///   grad_1 = -(s2 grad_2 + s3 grad_3),  grad_0 = -(grad_1 + grad_2 + grad_3).
/// How grad_2 and grad_3 are divided out is the caller's (hingeWingFactors, or the force
/// kernel's single division under the lever floor).
struct HingeLane {
  float n1x, n1y, n1z, n2x, n2y, n2z;
  float n1sq, n2sq;  ///< |N1|^2, |N2|^2 (not clamped)
  float el, invEl;   ///< |e|, 1 / |e|
  float alpha;       ///< signed dihedral angle, in (-pi, pi]
  float s2, s3;      ///< s_k = (x_k - x0) . e / |e|^2
};

inline HingeLane hingeLane(float ex, float ey, float ez, float ax, float ay, float az, float bx,
                           float by, float bz) {
  HingeLane h;
  h.n1x = ey * az - ez * ay, h.n1y = ez * ax - ex * az, h.n1z = ex * ay - ey * ax;
  h.n2x = by * ez - bz * ey, h.n2y = bz * ex - bx * ez, h.n2z = bx * ey - by * ex;
  const float e2raw = ex * ex + ey * ey + ez * ez;
  const float e2 = e2raw > 1e-24f ? e2raw : 1e-24f;
  h.el = std::sqrt(e2);
  h.invEl = 1.0f / h.el;
  const float sinTerm = -h.el * (h.n1x * bx + h.n1y * by + h.n1z * bz);
  const float cosTerm = h.n1x * h.n2x + h.n1y * h.n2y + h.n1z * h.n2z;
  h.alpha = fastAtan2(sinTerm, cosTerm);
  h.n1sq = h.n1x * h.n1x + h.n1y * h.n1y + h.n1z * h.n1z;
  h.n2sq = h.n2x * h.n2x + h.n2y * h.n2y + h.n2z * h.n2z;
  const float inv2 = h.invEl * h.invEl;
  h.s2 = (ax * ex + ay * ey + az * ez) * inv2;
  h.s3 = (bx * ex + by * ey + bz * ez) * inv2;
  return h;
}

/// @brief The wing factors r2 = -|e| / |N1|^2, r3 = -|e| / |N2|^2 (grad_2 = r2 N1,
/// grad_3 = r3 N2), collapsed faces clamped at |N|^2 = 1e-24.
inline void hingeWingFactors(const HingeLane& h, float& r2, float& r3) {
  r2 = -h.el / (h.n1sq > 1e-24f ? h.n1sq : 1e-24f);
  r3 = -h.el / (h.n2sq > 1e-24f ? h.n2sq : 1e-24f);
}

/// @brief hingeLane of the hinge (x0, x1; x2, x3).
inline HingeLane hingeLane(const Vec3f& x0, const Vec3f& x1, const Vec3f& x2, const Vec3f& x3) {
  const Vec3f e = x1 - x0, a = x2 - x0, b = x3 - x0;
  return hingeLane(e.x(), e.y(), e.z(), a.x(), a.y(), a.z(), b.x(), b.y(), b.z());
}

/// @brief Signed dihedral angle alpha of the hinge (x0, x1; x2, x3), the definition above
/// as written (the rest angles; hingeLane computes the same angle in the loops' form).
inline float dihedralAngle(const Vec3f& x0, const Vec3f& x1, const Vec3f& x2, const Vec3f& x3) {
  const Vec3f e = x1 - x0;
  const Vec3f n1 = e.cross(x2 - x0);
  const Vec3f n2 = (x3 - x0).cross(e);
  return fastAtan2(n1.cross(n2).dot(e), e.norm() * n1.dot(n2));
}

/// @brief The lever floor's factor lambda = min(1, |N1|^2 / f1, |N2|^2 / f2) for floors
/// f1, f2 > 0 (1 when a floor is 0: no guard).
inline float leverFloorScale(float normalSq1, float normalSq2, float floor1, float floor2) {
  float s = 1.0f;
  if (floor1 > 0.0f) s = std::min(s, normalSq1 / floor1);
  if (floor2 > 0.0f) s = std::min(s, normalSq2 / floor2);
  return s;
}

/// @brief grad_k alpha for k = 0..3 (Bridson et al. 2003), finite at flat hinges; with
/// floors f1, f2 > 0 on |N1|^2 and |N2|^2, lambda grad_k alpha (the guard above).
inline void dihedralAngleGradient(const Vec3f& x0, const Vec3f& x1, const Vec3f& x2,
                                  const Vec3f& x3, Vec3f grad[4], float minNormalSq1 = 0.0f,
                                  float minNormalSq2 = 0.0f) {
  const HingeLane h = hingeLane(x0, x1, x2, x3);
  const float lambda = leverFloorScale(h.n1sq, h.n2sq, minNormalSq1, minNormalSq2);
  float r2, r3;
  hingeWingFactors(h, r2, r3);
  grad[2] = (lambda * r2) * Vec3f(h.n1x, h.n1y, h.n1z);
  grad[3] = (lambda * r3) * Vec3f(h.n2x, h.n2y, h.n2z);
  grad[1] = -(h.s2 * grad[2] + h.s3 * grad[3]);
  grad[0] = -(grad[1] + grad[2] + grad[3]);
}

/// @brief Torsion forces F_k = -w wrap(alpha - alpha0) grad_k alpha on the hinge's four
/// vertices (with the lever floors of dihedralAngleGradient).
inline void torsionForces(const Vec3f& x0, const Vec3f& x1, const Vec3f& x2, const Vec3f& x3,
                          float restAngle, float w, Vec3f force[4], float minNormalSq1 = 0.0f,
                          float minNormalSq2 = 0.0f) {
  Vec3f g[4];
  dihedralAngleGradient(x0, x1, x2, x3, g, minNormalSq1, minNormalSq2);
  const float m = w * wrapAngle(dihedralAngle(x0, x1, x2, x3) - restAngle);
  for (int k = 0; k < 4; ++k) force[k] = -m * g[k];
}

/// @brief Potential E = w d_alpha^2 / 2 of one hinge (J).
inline double torsionEnergy(float angle, float restAngle, double w) {
  const double d = wrapAngle(angle - restAngle);
  return 0.5 * w * d * d;
}

}  // namespace simulcap
