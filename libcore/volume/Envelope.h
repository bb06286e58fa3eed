#pragma once
/// @file Envelope.h
/// @brief The closed outer envelope of a dressed body (the generator's gt/canonical/outer.ply,
/// the reference of the fuse evaluation): the union of the body's level set and each garment
/// sheet thickened into a shell, meshed at the zero level set (OpenVDB).

#include <vector>

#include <openvdb/openvdb.h>

#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief The zero level set of @p grid as a triangle mesh (OpenVDB volumeToMesh, quads
/// split, @p adaptivity 0 = uniform to 1 = fewest faces on flat parts), oriented
/// counter-clockwise from outside (by its signed volume).
TriMesh levelSetMesh(const openvdb::FloatGrid& grid, double adaptivity = 0.0);

/// @brief The envelope of closed @p body and open @p garments (each thickened to
/// @p thicknessM, centred on the sheet), at voxel @p voxelM: OpenVDB meshToLevelSet,
/// meshToUnsignedDistanceField minus half the thickness, csgUnion, volumeToMesh. Closed,
/// counter-clockwise from outside; the garments' inner faces (towards the body) are kept
/// where a gap separates them from the body, so "outer" means the union's boundary, seen
/// from outside only where it is visible.
TriMesh dressedEnvelope(const TriMesh& body, const std::vector<const TriMesh*>& garments, double thicknessM,
                        double voxelM);

}  // namespace simulcap
