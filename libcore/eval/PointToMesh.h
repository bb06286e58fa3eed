#pragma once
/// @file PointToMesh.h
/// @brief Unsigned distance from query points to a triangle mesh, and to a point set.
///
/// PointToMesh: d(q, M) = min over faces f of |q - c_f(q)|, c_f(q) the closest point of the
/// (closed, filled) triangle f to q. Built once over the mesh as a CGAL AABB tree of its
/// triangles (double precision, triangle soup: no manifoldness needed; degenerate faces act
/// as segments or points). Vertices used by no face play no part.
/// PointToPointSet: d(q, P) = min over p in P of |q - p| (CGAL k-d tree).
///
/// Both are immutable after construction; const queries may run concurrently. The batch
/// functions run in parallel (TBB) and each result depends only on its query point, so
/// they equal the one-point calls exactly, for any thread count.

#include "mesh/TriMesh.h"

#include <memory>
#include <vector>

namespace simulcap {

/// Closest point on a mesh to a query point.
struct ClosestPoint {
  Vec3f point = Vec3f::Zero();  ///< the closest point on the surface
  float distance = 0;           ///< |query - point| (computed in double, then rounded)
  int face = -1;                ///< index of the face it lies on (ties: any one, fixed)
};

class PointToMesh {
 public:
  /// @brief Builds the tree; throws std::invalid_argument for a mesh without faces or one
  /// that fails validateMesh() (indices out of range, non-finite positions).
  explicit PointToMesh(const TriMesh& mesh);
  ~PointToMesh();
  PointToMesh(PointToMesh&&) noexcept;
  PointToMesh& operator=(PointToMesh&&) noexcept;

  /// @brief Closest surface point, its distance and face. Throws for a non-finite @p q.
  ClosestPoint closest(const Vec3f& q) const;
  /// @brief d(q, M).
  float distance(const Vec3f& q) const;

  /// @brief closest() for every point, in parallel; throws if any point is non-finite.
  std::vector<ClosestPoint> closest(const std::vector<Vec3f>& queries) const;
  /// @brief distance() for every point, in parallel; throws if any point is non-finite.
  std::vector<float> distances(const std::vector<Vec3f>& queries) const;

  /// @brief Number of triangles in the tree.
  std::size_t faceCount() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class PointToPointSet {
 public:
  /// @brief Builds the k-d tree; throws std::invalid_argument for an empty or non-finite set.
  explicit PointToPointSet(const std::vector<Vec3f>& points);
  ~PointToPointSet();
  PointToPointSet(PointToPointSet&&) noexcept;
  PointToPointSet& operator=(PointToPointSet&&) noexcept;

  /// @brief Index of the nearest point of the set (ties: any one, fixed).
  std::size_t nearest(const Vec3f& q) const;
  /// @brief d(q, P).
  float distance(const Vec3f& q) const;
  /// @brief distance() for every point, in parallel; throws if any point is non-finite.
  std::vector<float> distances(const std::vector<Vec3f>& queries) const;

  /// @brief Number of points in the set.
  std::size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace simulcap
