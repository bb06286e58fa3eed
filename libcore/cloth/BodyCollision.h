#pragma once
/// @file BodyCollision.h
/// @brief Body-cloth static collision handling (paper Sec. 4.2.1, "3) Collision
/// Handling"; Provot 1997, "Collision and self-collision handling in cloth model dedicated
/// to design garments", Sec. 3-4: a vertex behind the obstacle is put back on its surface
/// and its normal velocity is removed): a ClothHooks implementation (ClothHooks.h).
///
/// The body is a triangle mesh whose vertices move linearly from the previous frame B0 to
/// the current one B1 across the solver's steps: at step s, B(alpha) = (1 - alpha) B0 +
/// alpha B1 with alpha = solver.bodyAlpha(s).
///
/// Once per frame (beginFrame) every cloth vertex x searches its closest body point within
/// the cutoff R = searchRadius + thickness + max_j |B1_j - B0_j - T| (T the body's mean
/// displacement over the frame, so a walking body's translation does not count; a uniform grid of cells
/// of about searchRadius over the triangles' boxes swept over the frame; last frame's
/// triangle, tried first, keeps the visited region to a few cells) and caches the
/// triangle t and the barycentric coordinates (b0, b1, b2) of that point. In each step the contact plane moves with the
/// interpolated body:
///
///   p(alpha) = sum_k b_k B_tk(alpha),   n(alpha) = normalize((B_t1 - B_t0) x (B_t2 - B_t0))
///   d = (x - p) . n;   if d < thickness:  x += (thickness - d) n,
///   u = v - v_body (v_body = (p(1) - p(0)) / frame time);  u_n = u . n;  if u_n < 0:
///   v -= u_n n  and the tangential part u_t shrinks by mu |u_n| (Coulomb, Bridson et al.
///   2002 Sec. 7.2), never reversing.
///
/// A vertex searches again in a step when it moved more than searchRadius relative to its
/// cached contact point since the last search (or, without a contact, more than
/// searchRadius relative to the frame translating with T: the cutoff then guarantees the
/// body cannot reach it in the frame).
///
/// Why a uniform grid and no CGAL AABB tree: the triangles move every frame, so the
/// structure is cellEntries_), rebuilt per frame. a counting-sort grid is O(n) to build into arrays whose
/// capacity is kept, and the queries only need the fixed cutoff R.
///
/// Every vertex is handled independently (TBB over vertices, no shared writes), so the
/// result does not depend on the thread count. No allocation in a step.

#include <vector>

#include "cloth/ClothState.h"
#include "mesh/TriMesh.h"

namespace simulcap {

class ClothSolver;

class Config;

/// @brief Constants of the body collision ("cloth.collision" in the config).
struct BodyCollisionParams {
  float thickness = 0.004f;     ///< the cloth is kept this far outside the body, m
  float searchRadius = 0.02f;   ///< re-search after moving this far since the search, m
  float friction = 0.3f;        ///< Coulomb coefficient mu on the relative velocity

  /// @brief Reads "cloth.collision"; out-of-range values throw UsageError naming the key.
  static BodyCollisionParams fromConfig(const Config& config);
};

/// @brief Closest point on triangle (a, b, c) to @p p (Ericson 2005, "Real-Time Collision
/// Detection" Sec. 5.1.5); writes the barycentric coordinates of the point to @p bary.
Vec3f closestPointOnTriangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c,
                             Vec3f& bary);

class BodyCollider {
 public:
  /// @brief A body with @p faces (counter-clockwise seen from outside, closed) at
  /// @p positions, which are both the previous and the current frame until
  /// setBodyPositions. Throws std::invalid_argument on an out-of-range index.
  BodyCollider(std::vector<Vec3i> faces, const std::vector<Vec3f>& positions,
               BodyCollisionParams params = {});

  /// @brief The body of the next frame: the current positions become the previous ones
  /// and @p positions (same size) the current ones. Call before solver.advanceFrame.
  void setBodyPositions(const std::vector<Vec3f>& positions);

  /// @brief The constants.
  const BodyCollisionParams& params() const { return params_; }
  /// @brief Body vertices at interpolation factor @p alpha into a caller's array.
  void bodyAt(float alpha, std::vector<Vec3f>& out) const;

  // --- ClothHooks -------------------------------------------------------------------
  /// @brief Builds the grid over the frame's swept triangles and searches every vertex.
  void beginFrame(ClothSolver& s);
  /// @brief Nothing (F_m is not touched).
  void beforeStep(ClothSolver&, int) {}
  /// @brief Moves the contact planes to bodyAlpha(step), re-searches vertices that left
  /// their neighbourhood, projects penetrating vertices out and fixes their velocity.
  void afterStep(ClothSolver& s, int step);
  /// @brief Nothing.
  void endFrame(ClothSolver&) {}

  /// @brief Vertices that searched again during the last frame (diagnostics).
  long researchesLastFrame() const;
  /// @brief Vertices with a cached contact now.
  int contactCount() const;

  /// @brief Builds this frame's search grid (beginFrame does; for tests and tools).
  void buildGrid();
  /// @brief Closest body triangle to @p p within the frame's cutoff with the body at
  /// @p alpha (after buildGrid), its barycentrics in @p bary; -1 if none (ties: the lowest
  /// index). @p hint (a triangle or -1) is tried first: it only speeds the search up (its
  /// distance bounds the others'), never changes the result.
  int search(const Vec3f& p, float alpha, Vec3f& bary, int hint = -1) const;
  /// @brief The frame's search cutoff (valid after buildGrid).
  float cutoff() const { return cutoff_; }

 private:
  Vec3f bodyVertex(int j, float alpha) const {
    return (1.0f - alpha) * prev_[j] + alpha * cur_[j];
  }
  void searchVertex(int v, const Vec3f& x, float alpha);

  std::vector<Vec3i> faces_;
  std::vector<Vec3f> prev_, cur_;
  BodyCollisionParams params_;
  float cutoff_ = 0.0f;

  // Uniform grid (CSR: cellStart_ of size cells + 1, cellEntries_), rebuilt per frame.
  Vec3f gridMin_ = Vec3f::Zero();
  float cellSize_ = 1.0f, invCell_ = 1.0f;
  int dims_[3] = {1, 1, 1};
  std::vector<int> cellStart_;
  std::vector<int> triCellLo_, triCellHi_;  // 3 ints each per triangle
  /// A grid entry: the triangle's box swept over the frame, copied into the cell lists so
  /// that a query reads them in sequence.
  struct CellEntry {
    float lo[3], hi[3];
    int tri;
  };
  /// Per triangle, contiguous: corners at the frame start and end, and its box at the end
  /// (the box at alpha lies within the interpolation of the two boxes).
  struct TriangleFrame {
    Vec3f a0, b0, c0, a1, b1, c1;
    Vec3f lo0, hi0, lo1, hi1;  ///< boxes at the start and, less T, at the end
  };
  std::vector<CellEntry> cellEntries_;
  std::vector<TriangleFrame> triFrame_;
  Vec3f translation_ = Vec3f::Zero();  ///< the body's mean displacement over the frame
  std::vector<int> fillCursor_;

  // Per cloth vertex cache.
  std::vector<int> tri_;          ///< cached body triangle, -1 none
  std::vector<Vec3f> bary_;       ///< barycentric coordinates of the contact point
  std::vector<Vec3f> offset_;     ///< x - p at the search (x alone without contact)
  std::vector<int> researched_;   ///< per vertex, re-searches in this frame
  /// Per vertex, the cached triangle's corners at the frame start and end (copied at the
  /// search), so that every step reads them in sequence instead of from the body arrays.
  struct ContactCorners {
    Vec3f a0, b0, c0, a1, b1, c1;
  };
  std::vector<ContactCorners> corners_;
};

}  // namespace simulcap
