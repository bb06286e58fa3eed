#pragma once
/// @file DefaultBodyMesh.h
/// @brief Internal to the default body generator: meshing the anatomy's implicit surface
/// once (OpenVDB level set -> volumeToMesh -> CGAL isotropic remeshing with projection
/// onto the implicit surface) and mesh checks.

#include <Eigen/Core>
#include <vector>

#include "body/DefaultBodyAnatomy.h"
#include "mesh/TriMesh.h"

namespace simulcap::default_body {

struct BodySurface {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Vec3i> faces;  ///< counter-clockwise seen from outside
};

/// @brief Moves @p p onto the zero level of the anatomy's implicit function (a few
/// Newton steps along the numerical gradient).
Eigen::Vector3d projectToSurface(const Anatomy& anatomy, Eigen::Vector3d p);

/// @brief A region remeshed finer after the uniform pass (faces with their centroid
/// inside @p box get edges of @p edge).
struct RefineRegion {
  Eigen::Vector3d boxMin, boxMax;
  double edge;
};

/// @brief Meshes the anatomy: level set at @p voxelSize, OpenVDB's volumeToMesh (adaptive), then
/// (if @p targetEdge > 0) CGAL isotropic remeshing to that edge length with every moved
/// or created vertex projected onto the implicit surface, then each of @p refine remeshed
/// at its own edge length the same way. Deterministic.
BodySurface meshAnatomy(const Anatomy& anatomy, double voxelSize, double targetEdge, int iterations,
                        const std::vector<RefineRegion>& refine = {});

}  // namespace simulcap::default_body
