#pragma once
/// @file ClothCcd.h
/// @brief Continuous collision detection kernels for cloth-cloth contact (Provot 1997,
/// "Collision and self-collision handling in cloth model dedicated to design garments",
/// Sec. 3.2; robust form of Bridson, Fedkiw and Anderson 2002, "Robust treatment of
/// collisions, contact and friction for cloth animation", Sec. 6.4).
///
/// Over one step every vertex moves on a straight line, x(t) = x^0 + t (x^1 - x^0),
/// t in [0, 1]. Four points become coplanar when
///
///   f(t) = ((x1(t) - x0(t)) x (x2(t) - x0(t))) . (x3(t) - x0(t)) = 0,
///
/// a cubic in t (vertex-triangle: x0, x1, x2 the triangle and x3 the vertex; edge-edge:
/// edges (x0, x1) and (x2, x3), written as (x1 - x0) x (x3 - x2) . (x2 - x0)). The
/// kernels find the roots in [0, 1] in increasing order (split at the cubic's critical
/// points, bisection on each monotone piece, in double precision), and at each root test
/// whether the primitives are actually within @p eta of each other (the point inside the
/// triangle, or the closest points of the two segments): the first such root is the time
/// of impact. A discrete test at t = 1 misses a vertex that crossed a triangle within the
/// step; this one does not.
///
/// ClothSelfCollider runs them as a ClothHooks afterStep over the cloth's own faces and
/// edges (one model holds all layers). Broad phase: a uniform grid over the triangles'
/// boxes swept over the step and inflated by eta, rebuilt each pass. Response (Provot 1997
/// Sec. 4, as an inelastic position/velocity correction): for a hit with weights c_i
/// (vertex-triangle: 1, -w0, -w1, -w2; edge-edge: (1 - s), s, -(1 - u), -u) along normal n,
/// the end-of-step relative normal separation d1 = sum c_i x1_i . n is set to sgn(d0) eta
/// (d0 the separation at the step's start, so the primitives stay on the side they came
/// from): x1_i += c_i m_i^-1 (sgn(d0) eta - d1) / (sum_j c_j^2 m_j^-1) n and
/// v_i += that / dt (pinned vertices: m^-1 = 0). Passes repeat (at most maxPasses) until no
/// hit remains. Serial and in index order: independent of the thread count. Not done: the
/// fail-safe rigid impact zones of Bridson et al. 2002 Sec. 7.4 when passes run out.

#include <vector>

#include "mesh/TriMesh.h"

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

/// @brief Roots of c0 + c1 t + c2 t^2 + c3 t^3 in [0, 1], increasing, written to
/// @p roots (at most 3); returns the count. Exact zero intervals (all coefficients 0)
/// report t = 0.
int cubicRootsInUnitInterval(double c0, double c1, double c2, double c3, double roots[3]);

/// @brief Earliest time at which vertex p (p0 -> p1) comes within @p eta of triangle
/// (a, b, c) (a0 -> a1, ...) through a coplanarity of the four points; false if none.
bool vertexTriangleImpact(const Vec3f& p0, const Vec3f& a0, const Vec3f& b0, const Vec3f& c0,
                          const Vec3f& p1, const Vec3f& a1, const Vec3f& b1, const Vec3f& c1,
                          float eta, CcdHit& hit);

/// @brief Earliest time at which edge (x0, x1) comes within @p eta of edge (x2, x3)
/// through a coplanarity of the four points; false if none.
bool edgeEdgeImpact(const Vec3f& x00, const Vec3f& x10, const Vec3f& x20, const Vec3f& x30,
                    const Vec3f& x01, const Vec3f& x11, const Vec3f& x21, const Vec3f& x31,
                    float eta, CcdHit& hit);

/// @brief Closest points of segments (p, q) and (r, s): parameters @p a on the first and
/// @p b on the second, both clamped to [0, 1] (Ericson 2005, Sec. 5.1.9); returns the
/// squared distance.
float segmentSegmentClosest(const Vec3f& p, const Vec3f& q, const Vec3f& r, const Vec3f& s,
                            float& a, float& b);

class ClothSolver;

/// @brief Constants of the cloth-cloth collision.
struct ClothCcdParams {
  float eta = 0.002f;  ///< the kept separation between layers, m
  int maxPasses = 4;   ///< detection/response passes per step
};

/// @brief Cloth-cloth continuous collision (vertex-triangle and edge-edge) as a ClothHooks.
class ClothSelfCollider {
 public:
  /// @brief Prepares the edge list and grid arrays for the solver's model.
  ClothSelfCollider(const ClothSolver& s, ClothCcdParams params = {});

  /// @brief Nothing.
  void beginFrame(ClothSolver&) {}
  /// @brief Nothing.
  void beforeStep(ClothSolver&, int) {}
  /// @brief Detects and resolves crossings between previousPositions() and state().x.
  void afterStep(ClothSolver& s, int step);
  /// @brief Nothing.
  void endFrame(ClothSolver&) {}

  /// @brief The constants.
  const ClothCcdParams& params() const { return params_; }
  /// @brief Hits resolved since construction (diagnostics).
  long hits() const { return hits_; }
  /// @brief Steps that ended with a hit still unresolved after maxPasses.
  long unresolvedSteps() const { return unresolved_; }

 private:
  void buildGrid(const std::vector<Vec3f>& x0, const std::vector<Vec3f>& x1);
  bool applyCorrection(ClothSolver& s, const int* idx, const float* c, int n,
                       const Vec3f& normal);

  ClothCcdParams params_;
  std::vector<Vec3i> faces_;
  std::vector<int> edges_;  ///< 2 per edge
  std::vector<float> invMass_;
  std::vector<Vec3f> x0_, x1_;  ///< step start / end as 3-vectors (scratch)
  Vec3f gridMin_ = Vec3f::Zero();
  float invCell_ = 1.0f;
  int dims_[3] = {1, 1, 1};
  std::vector<int> cellStart_, cellTris_, cursor_, triCell_;
  std::vector<Vec3f> triLo_, triHi_;  ///< swept triangle boxes inflated by eta
  long hits_ = 0, unresolved_ = 0;
};

}  // namespace simulcap
