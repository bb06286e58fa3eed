#pragma once
/// @file ClothShapes.h
/// @brief Procedural cloth meshes for tests and benchmarks (the garments built from the
/// body model come later). All are open 2-manifolds with boundary, faces counter-clockwise
/// seen from the side that u x v points to (the outside, for the tube).

#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief A rectangular sheet of (nu + 1) x (nv + 1) vertices at spacing @p h along the
/// unit directions @p u and @p v from @p origin: vertex (i, j) = origin + i h u + j h v
/// has index j (nu + 1) + i. Each square is split along alternating diagonals
/// (checkerboard), which makes the sheet's in-plane response nearly isotropic.
TriMesh makeClothGrid(int nu, int nv, float h, const Vec3f& origin = Vec3f::Zero(),
                      const Vec3f& u = Vec3f::UnitX(), const Vec3f& v = Vec3f::UnitY());

/// @brief An equilateral triangle lattice with edge @p h: nv + 1 rows of nu + 1 vertices,
/// rows sqrt(3)/2 h apart and odd rows shifted by h/2 (the "regular mesh" of
/// ClothParams::arealDensity: an interior vertex owns sqrt(3)/2 h^2). Vertex (i, j) has
/// index j (nu + 1) + i.
TriMesh makeClothLattice(int nu, int nv, float h, const Vec3f& origin = Vec3f::Zero(),
                         const Vec3f& u = Vec3f::UnitX(), const Vec3f& v = Vec3f::UnitY());

/// @brief An open tube (both ends open) around the z axis from z = z0 to z0 + height,
/// with about @p edge long edges: rings of round(2 pi r / edge) vertices, alternate rings
/// rotated by half a segment so the triangles are nearly equilateral.
TriMesh makeClothTube(float radius, float height, float edge, float z0 = 0.0f);

}  // namespace simulcap
