#pragma once
/// @brief Procedural bodies shared by the cloth tests.

#include "mesh/TriMesh.h"

namespace simulcap::test {

/// A capsule of radius @p r around the x axis, cylinder length @p len, centred at 0: a UV
/// sphere whose halves x > 0 and x < 0 are moved apart by len (a closed mesh).
inline TriMesh makeCapsuleX(float r, float len) {
  TriMesh m = makeUvSphere(Vec3f::Zero(), r, 16, 32);
  for (Vec3f& p : m.vertices) {
    if (p.x() > 1e-6f) p.x() += 0.5f * len;
    if (p.x() < -1e-6f) p.x() -= 0.5f * len;
  }
  return m;
}

}  // namespace simulcap::test
