#pragma once
/// @file Visibility.h
/// @brief Which points of a surface a camera sees, judged against the z-buffer of the
/// whole scene (body and every garment), and helpers to split a mesh by the result.
///
/// Rule. All meshes are rendered with the libcore Rasterizer into one z-buffer (camera
/// frame, depth z along the optical axis, 0 = nothing; meshes[k] drawn as layer k). A point
/// p with camera-frame coordinates (x, y, z) is VISIBLE iff
///   z > near_m,  (u, v) = project(p) lies inside the image, and at the pixel
///   (round(u), round(v)) whose centre is nearest, either nothing was drawn or
///   z <= z_surf + tol,   tol = depth_tolerance_m + relative_tolerance * z,
/// where z_surf is the depth at which p's own viewing ray (camera centre through p) meets
/// the plane of the face drawn at that pixel: z_surf = z (n . a) / (n . p), n the face
/// normal, a one of its vertices (the pixel's z-buffer depth instead where the ray is
/// parallel to the plane or the result is not a positive depth).
/// In words: no rendered surface along p's ray lies more than tol in front of p.
///
/// Why the plane and not the z-buffer value: the pixel centre is up to half a pixel off p's
/// ray, and on a surface seen at a grazing angle the depth changes a lot across half a
/// pixel (one pixel is 6.7 mm wide at 2 m with f = 300 px; at 80 degrees incidence half of
/// it is ~19 mm in depth), which would hide points of the very surface drawn there. The
/// face's plane on p's own ray is exact for a vertex of that face and within the surface's
/// bending over half a pixel otherwise. Points whose pixel shows nothing count as visible
/// (nothing hides them). Expect a band of mixed answers within about a pixel of a
/// silhouette or an occlusion edge, where the nearest pixel shows the surface beside p.
/// (tests/eval/test_visibility: a 0.3 m sphere at 2 m, f = 300 px, 3122 vertices: 88 differ
/// from the analytic facing split, all within 0.55 px of the silhouette.)
/// The 5 mm default is the accuracy scale of the evaluation (Kinect-class depth noise).

#include "camera/PinholeCamera.h"
#include "mesh/TriMesh.h"
#include "render/Rasterizer.h"

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace simulcap {

struct VisibilityOptions {
  float depth_tolerance_m = 0.005f;  ///< absolute part of tol (metres)
  float relative_tolerance = 0.0f;   ///< tol grows by this times z (e.g. 0.005 = 0.5%)
  RasterOptions raster;              ///< culling and near plane of the render and the test
};

/// @brief Classify camera-frame points against what @p rendered drew since its last clear()
/// (see the file comment), @p meshes[k] being the mesh it drew as layer k with the pose
/// @p world_to_camera (as Rasterizer::render(meshes, world_to_camera) does). mask[i] = 1
/// visible, 0 not. Throws for non-finite points or a drawn layer that @p meshes lacks.
std::vector<std::uint8_t> classifyVisible(const Rasterizer& rendered,
                                          const std::vector<const TriMesh*>& meshes,
                                          const Eigen::Matrix4f& world_to_camera,
                                          const std::vector<Vec3f>& points_camera,
                                          const VisibilityOptions& options = {});

/// @brief Per-vertex visibility of meshes[target] in a scene of @p meshes (the target among
/// them), all given in world coordinates: p_cam = world_to_camera * p (a rigid 4x4 whose
/// bottom row is (0, 0, 0, 1); e.g. inverse(T_main_from_cam) for a reference camera when
/// the meshes are in main-camera coordinates).
std::vector<std::uint8_t> visibleVertices(const PinholeCamera& camera,
                                          const std::vector<const TriMesh*>& meshes,
                                          std::size_t target,
                                          const Eigen::Matrix4f& world_to_camera,
                                          const VisibilityOptions& options = {});
/// @brief As above with the meshes already in camera coordinates.
std::vector<std::uint8_t> visibleVertices(const PinholeCamera& camera,
                                          const std::vector<const TriMesh*>& meshes,
                                          std::size_t target,
                                          const VisibilityOptions& options = {});

/// @brief Visibility of arbitrary world points (e.g. surface samples of one of the meshes)
/// among the @p occluders (every mesh of the scene).
std::vector<std::uint8_t> visiblePoints(const PinholeCamera& camera,
                                        const std::vector<const TriMesh*>& occluders,
                                        const std::vector<Vec3f>& points,
                                        const Eigen::Matrix4f& world_to_camera,
                                        const VisibilityOptions& options = {});

/// Indices split by a mask.
struct MaskSplit {
  std::vector<int> selected;    ///< indices i with mask[i] != 0, ascending
  std::vector<int> unselected;  ///< the others, ascending
};

/// @brief The indices of set and unset mask entries.
MaskSplit splitByMask(const std::vector<std::uint8_t>& mask);

/// @brief points[i] for every i with (mask[i] != 0) == keep. Throws on a size mismatch.
std::vector<Vec3f> selectPoints(const std::vector<Vec3f>& points,
                                const std::vector<std::uint8_t>& mask, bool keep = true);

/// @brief The faces of @p mesh whose three vertices are all set in @p vertex_mask, with the
/// vertices they use (in their original order; normals and colours carried along).
/// Throws on a size mismatch. The result may be empty.
TriMesh submeshOfVertices(const TriMesh& mesh, const std::vector<std::uint8_t>& vertex_mask);

}  // namespace simulcap
