#pragma once
// Geometric checks on synthetic sequences shared by the tests of the tiny and short
// presets.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "body/Skeleton.h"
#include "mesh/TriMesh.h"

namespace simulcap::test {

/// Distance of @p p from the segment a-b and the parameter t in [0, 1] of its foot.
inline double segmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                              const Eigen::Vector3d& b, double* t) {
  const Eigen::Vector3d ab = b - a;
  *t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + *t * ab - p).norm();
}

/// @brief The smallest distance between the two trouser legs on the thigh: the vertices
/// of @p lower whose nearest thigh (hip to knee joint, @p joints in the mesh's frame) is
/// the left or the right one between @p from and @p to of its length (default: the lower
/// half, from mid-thigh to the knee; nearer the hip the crotch joins the legs), the minimum
/// over pairs of one left and one right vertex; -1 if a side has no vertex there.
/// Rigid-invariant (any frame, any heading).
inline double trouserLegGap(const TriMesh& lower, const std::array<Eigen::Vector3d, 24>& joints,
                            double from = 0.5, double to = 1.0) {
  std::vector<Eigen::Vector3d> left, right;
  for (const Vec3f& vf : lower.vertices) {
    const Eigen::Vector3d v = vf.cast<double>();
    double tl = 0, tr = 0;
    const double dl = segmentDistance(v, joints[kLeftHip], joints[kLeftKnee], &tl);
    const double dr = segmentDistance(v, joints[kRightHip], joints[kRightKnee], &tr);
    if (dl < dr && tl > from && tl < to) left.push_back(v);
    if (dr < dl && tr > from && tr < to) right.push_back(v);
  }
  double gap = left.empty() || right.empty() ? -1.0 : std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& a : left)
    for (const Eigen::Vector3d& b : right) gap = std::min(gap, (a - b).norm());
  return gap;
}

}  // namespace simulcap::test
