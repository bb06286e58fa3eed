#pragma once
/// @file MeshSection.h
/// @brief Plane sections of triangle meshes: the closed loops where the plane
/// x[axis] = value cuts the surface (the leg separation check of stage mesh).

#include <vector>

#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief The loops of the section of @p m by the plane x[@p axis] = @p value, each as its
/// crossing points in order. A vertex on the plane counts as above it. Open chains (the
/// section of an open surface) are returned too; @p closed (if given) says which loops close.
std::vector<std::vector<Vec3f>> planeSectionLoops(const TriMesh& m, int axis, float value,
                                                  std::vector<bool>* closed = nullptr);

}  // namespace simulcap
