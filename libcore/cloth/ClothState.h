#pragma once
/// @file ClothState.h
/// @brief The per-vertex dynamic state of a cloth: positions, velocities and the external
/// force F_m (paper Fig. 4a: F_e = G + F_m; the depth-fitting force of Sec. 4.2.2 plugs in
/// as F_m).
///
/// Layout: one flat array per quantity, each entry a 16-byte float4 (x, y, z, 0) as in
/// NvCloth's particle arrays, so gathering a neighbour's position or an element's force is
/// a single aligned load. The w lane is always 0. Per-element data (springs, hinges) are
/// separate flat arrays in ClothModel (structure of arrays).

#include <Eigen/Core>
#include <vector>

#include "mesh/TriMesh.h"

namespace simulcap {

using Vec4f = Eigen::Vector4f;

/// @brief (x, y, z, 0) from a 3-vector.
inline Vec4f toVec4(const Vec3f& p) { return Vec4f(p.x(), p.y(), p.z(), 0.0f); }
/// @brief The xyz part.
inline Vec3f toVec3(const Vec4f& p) { return p.head<3>(); }

struct ClothState {
  std::vector<Vec4f> x;     ///< positions, m
  std::vector<Vec4f> v;     ///< velocities, m/s
  std::vector<Vec4f> fExt;  ///< external force F_m per vertex, N (gravity is separate)

  int size() const { return static_cast<int>(x.size()); }
};

/// @brief A copy of all velocities (saveVelocities / restoreVelocities): the depth-fitting
/// displacement must not leave extra velocity for the next simulation frame (Sec. 4.2.2).
struct VelocitySnapshot {
  std::vector<Vec4f> v;
};

}  // namespace simulcap
