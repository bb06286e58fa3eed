#pragma once
/// @file CcdKernels.h
/// @brief Stateless kernels of the cloth-cloth continuous collision detection (Provot 1997,
/// "Collision and self-collision handling in cloth model dedicated to design garments",
/// Sec. 3.2; robust form of Bridson, Fedkiw and Anderson 2002, "Robust treatment of
/// collisions, contact and friction for cloth animation", Sec. 6.4), and the cheap
/// conservative filters run before them. ClothLayerCollider (ClothCcd.h) uses them.
///
/// Over one step every vertex moves on a straight line, x(t) = x^0 + t (x^1 - x^0),
/// t in [0, 1]. Four points become coplanar when
///
///   f(t) = ((x1(t) - x0(t)) x (x2(t) - x0(t))) . (x3(t) - x0(t)) = 0,
///
/// a cubic in t (vertex-triangle: x0, x1, x2 the triangle and x3 the vertex; edge-edge:
/// edges (x0, x1) and (x2, x3), written as (x1 - x0) x (x3 - x2) . (x2 - x0)). The
/// kernels find the roots in [0, 1] in increasing order (split at the cubic's critical
/// points, safeguarded Newton / bisection on each monotone piece, in double precision), and
/// at each root test whether the primitives are actually within @p eta of each other (the
/// point inside the triangle, or the closest points of the two segments): the first such
/// root is the time of impact. A discrete test at t = 1 misses a vertex that crossed a
/// triangle within the step; this one does not.

#include <Eigen/Geometry>

#include "cloth/ClothState.h"

namespace simulcap {

/// @brief A time of impact: t in [0, 1] within the step, and the contact's weights
/// (vertex-triangle: barycentric coordinates of the point on the triangle; edge-edge:
/// (s, u, 0), the points x0 + s (x1 - x0) and x2 + u (x3 - x2)), and the contact normal
/// at t (triangle normal, or the direction between the two closest edge points).
struct CcdHit {
  double t = 1.0;
  Vec3f weights = Vec3f::Zero();
  Vec3f normal = Vec3f::Zero();
};

/// Squared length below which the direction between two closest points is taken as
/// undefined (m^2; 1e-12 m apart, far below float resolution at cloth scale): the edge-edge
/// normal falls back to the edges' cross product, or a proximity is not reported.
constexpr float kMinContactDirection2 = 1e-24f;

/// @brief Roots of c0 + c1 t + c2 t^2 + c3 t^3 in [0, 1], increasing, written to
/// @p roots (at most 3); returns the count. Exact zero intervals (all coefficients 0)
/// report t = 0. [0, 1] is cut at the critical points (roots of c1 + 2 c2 t + 3 c3 t^2,
/// by the stable quadratic formula, Press et al., Numerical Recipes, Sec. 5.6); a piece
/// whose ends differ in sign holds one root, found by safeguarded Newton iteration.
int cubicRootsInUnitInterval(double c0, double c1, double c2, double c3, double roots[3]);

/// @brief The coplanarity cubic of three edge vectors linear in t, A(t) = A0 + t (A1 - A0)
/// (likewise B, C): (A(t) x B(t)) . C(t) = c0 + c1 t + c2 t^2 + c3 t^3 (Provot 1997,
/// Sec. 3.2), written to @p c; expanded in double precision.
void coplanarityCubic(const Vec3f& A0, const Vec3f& B0, const Vec3f& C0, const Vec3f& A1,
                      const Vec3f& B1, const Vec3f& C1, double c[4]);

/// @brief Earliest time at which vertex p (p0 -> p1) comes within @p eta of triangle
/// (a, b, c) (a0 -> a1, ...) through a coplanarity of the four points; false if none.
/// The cubic of (b - a) x (c - a) . (p - a); normal (b - a) x (c - a) at the root.
bool vertexTriangleImpact(const Vec3f& p0, const Vec3f& a0, const Vec3f& b0, const Vec3f& c0,
                          const Vec3f& p1, const Vec3f& a1, const Vec3f& b1, const Vec3f& c1,
                          float eta, CcdHit& hit);

/// @brief Earliest time at which edge (x0, x1) comes within @p eta of edge (x2, x3)
/// through a coplanarity of the four points; false if none. The cubic of
/// (x1 - x0) x (x3 - x2) . (x2 - x0); normal from edge 1's closest point to edge 2's.
bool edgeEdgeImpact(const Vec3f& x00, const Vec3f& x10, const Vec3f& x20, const Vec3f& x30,
                    const Vec3f& x01, const Vec3f& x11, const Vec3f& x21, const Vec3f& x31,
                    float eta, CcdHit& hit);

/// @brief Closest points of segments (p, q) and (r, s): parameters @p a on the first and
/// @p b on the second, both clamped to [0, 1] (Ericson 2005, "Real-Time Collision
/// Detection", Sec. 5.1.9); returns the squared distance.
float segmentSegmentClosest(const Vec3f& p, const Vec3f& q, const Vec3f& r, const Vec3f& s,
                            float& a, float& b);

// ---------------------------------------------------------------------------------------
// Conservative filters (inline: they run on every cached pair in every step).

/// @brief Squared distance between the axis-aligned boxes [lo1, hi1] and [lo2, hi2]
/// (w lanes 0): |max(lo2 - hi1, lo1 - hi2, 0)|^2, a lower bound of the squared distance
/// of anything inside them.
inline float boxDistanceSquared(const Vec4f& lo1, const Vec4f& hi1, const Vec4f& lo2,
                                const Vec4f& hi2) {
  const Vec4f gap = (lo2 - hi1).cwiseMax(lo1 - hi2).cwiseMax(Vec4f::Zero());
  return gap.squaredNorm();
}

/// @brief Whether the boxes are more than @p eta apart along some axis (the swept boxes of
/// two primitives over a step: then they stay farther than eta apart during it).
inline bool sweptBoxesApart(const Vec4f& lo1, const Vec4f& hi1, const Vec4f& lo2,
                            const Vec4f& hi2, float eta) {
  const Vec4f e = Vec4f::Constant(eta);
  return ((lo1 - hi2).array() > e.array()).any() || ((lo2 - hi1).array() > e.array()).any();
}

/// Relative margin of noCoplanarity's sign test: its Bernstein coefficients must exceed
/// this times the product of the L1 norms of the edge vectors (an upper bound of their
/// size), far above the float rounding of the products (~1e-7 relative) yet far below any
/// configuration a cloth pair can be in without being near coplanar.
constexpr float kBernsteinMargin = 1e-5f;

/// @brief Whether f(t) = (A(t) x B(t)) . C(t), with A, B, C linear from A0 (t = 0) to A1
/// (t = 1), certainly has no root in [0, 1]: its cubic Bernstein coefficients
///
///   k0 = [A0 B0 C0], k1 = [A1 B0 C0] + [A0 B1 C0] + [A0 B0 C1] (times 1/3),
///   k2 = [A1 B1 C0] + [A1 B0 C1] + [A0 B1 C1] (times 1/3), k3 = [A1 B1 C1]
///
/// share a strict sign, by more than the margin kBernsteinMargin (a conservative prefilter
/// of the coplanarity cubic: a polynomial lies in the convex hull of its Bernstein
/// coefficients; Tang et al. 2010's non-penetration filters, here in Bernstein form; the
/// 1/3 does not change the signs and is left out). Also gives @p k3 and @p n11 = |A1 x B1|:
/// |k3| / |A1 x B1| is the distance at t = 1 of C's tip from the plane of A and B
/// (vertex-triangle) or between the two lines (edge-edge), a lower bound of the
/// primitives' distance.
inline bool noCoplanarity(const Vec4f& A0, const Vec4f& B0, const Vec4f& C0, const Vec4f& A1,
                          const Vec4f& B1, const Vec4f& C1, float& k3, float& n11) {
  // Eigen's vectorised cross3 (w = 0 in and out); building the cross product from scalars
  // made the compiler go through the stack, with store-forwarding stalls that cost more
  // than the arithmetic.
  const Vec4f x00 = A0.cross3(B0), x11 = A1.cross3(B1);
  const Vec4f xm = A1.cross3(B0) + A0.cross3(B1);
  const float k0 = x00.dot(C0);
  k3 = x11.dot(C1);
  n11 = x11.norm();
  if ((k0 > 0.0f) != (k3 > 0.0f)) return false;
  const float k1 = xm.dot(C0) + x00.dot(C1);
  const float k2 = x11.dot(C0) + xm.dot(C1);
  // L1 norms bound the lengths from above: a larger, still tiny, margin.
  const float tol = kBernsteinMargin * (A0.cwiseAbs().sum() + A1.cwiseAbs().sum()) *
                    (B0.cwiseAbs().sum() + B1.cwiseAbs().sum()) *
                    (C0.cwiseAbs().sum() + C1.cwiseAbs().sum());
  if (k0 > 0.0f) return k0 > tol && k1 > tol && k2 > tol && k3 > tol;
  return k0 < -tol && k1 < -tol && k2 < -tol && k3 < -tol;
}

}  // namespace simulcap
