#pragma once
/// @file Rasterizer.h
/// @brief CPU z-buffer rasterizer of triangle meshes into a PinholeCamera image.
///
/// Per pixel it keeps the nearest surface: depth z along the optical axis (metres, 0 =
/// nothing), the face index within its mesh (-1 = nothing), the layer id of that mesh
/// (-1 = nothing; several meshes such as body and garments share one z-buffer), and the
/// perspective-correct barycentrics of the pixel's point on that face.
///
/// Method. Vertices are projected once per mesh, u = fx x / z + cx, v = fy y / z + cy, and
/// snapped to 1/256 pixel (fixed point). Coverage is decided by integer edge functions
///   E_i(p) = (b - a) x (p - a)  for the edge a -> b opposite vertex i,
/// sampled at pixel centres (integer coordinates), stepped incrementally over the clamped
/// bounding box, one span (row or column) at a time. Integer arithmetic makes E exactly
/// antisymmetric on a shared edge, and the top-left fill rule (a centre exactly on an edge
/// belongs to the triangle only if that edge is a top or a left edge) makes every pixel
/// centre of a watertight mesh belong to exactly one triangle: no gaps, no double draws.
/// With l_i = E_i / sum_j E_j the screen-space barycentrics, 1/z is affine on screen, so
///   1/z = sum_i l_i / z_i,   b_i = (l_i / z_i) / (1/z)   (perspective-correct barycentrics).
/// The depth test keeps the nearer fragment; on an exact tie the earlier draw wins, so the
/// result depends only on the draw order, never on timing.
///
/// Near plane: triangles are CLIPPED against z = near_m (one or two sub-triangles whose
/// barycentrics still refer to the original face); triangles wholly nearer than near_m are
/// dropped. Triangles whose projection reaches beyond +-2^19 pixels (only possible for
/// vertices within a hair of the near plane far off-axis) are dropped.
///
/// Buffers are flat row-major arrays allocated once per camera; clear() resets only the
/// rectangle touched since the last clear, so a render allocates nothing after the first.
/// Single-threaded by design (deterministic; tests/bench/bench_rasterize: a 20k-triangle
/// sphere into 640x480 takes ~1.5 ms with back-face culling, ~3.3 ms without).

#include "camera/PinholeCamera.h"
#include "mesh/TriMesh.h"

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

namespace simulcap {

struct RasterOptions {
  bool cull_back_faces = false;  ///< drop triangles seen from behind (counter-clockwise
                                 ///< from outside is the front, as in TriMesh)
  float near_m = 0.01f;          ///< triangles are clipped against the plane z = near_m
};

/// Per-pixel results, row-major, index v * width + u.
struct RasterBuffers {
  int width = 0;
  int height = 0;
  std::vector<float> depth;            ///< z in metres, 0 = nothing
  std::vector<std::int32_t> face_id;   ///< face index in its mesh, -1 = nothing
  std::vector<std::int32_t> layer_id;  ///< layer of that mesh, -1 = nothing
  std::vector<Eigen::Vector3f> bary;   ///< barycentrics of the face's vertices 0, 1, 2 (sum 1);
                                       ///< zero where nothing

  /// @brief Flat index of pixel (u, v).
  std::size_t index(int u, int v) const { return static_cast<std::size_t>(v) * width + u; }
  /// @brief Depth as a CV_32FC1 image (a copy; metres, 0 = nothing).
  cv::Mat depthMat() const;
  /// @brief Face ids as a CV_32SC1 image (a copy; -1 = nothing).
  cv::Mat faceIdMat() const;
  /// @brief Layer ids as a CV_32SC1 image (a copy; -1 = nothing).
  cv::Mat layerIdMat() const;
};

class Rasterizer {
 public:
  /// @brief Allocates the buffers for @p camera's image size (cleared).
  explicit Rasterizer(const PinholeCamera& camera, const RasterOptions& options = {});

  /// @brief Reset the buffers to "nothing" (only the region touched since the last clear).
  void clear();

  /// @brief Draw @p mesh, given in camera coordinates, into the buffers as layer @p layer.
  void draw(const TriMesh& mesh, int layer = 0);
  /// @brief Draw @p mesh given in world coordinates: p_cam = world_to_camera * p (the
  /// affine part of the 4x4 matrix is used, the bottom row is assumed (0, 0, 0, 1)).
  void draw(const TriMesh& mesh, const Eigen::Matrix4f& world_to_camera, int layer = 0);
  /// @brief Draw raw arrays; @p world_to_camera may be null (vertices in camera frame).
  void draw(const std::vector<Vec3f>& vertices, const std::vector<Vec3i>& faces, int layer,
            const Eigen::Matrix4f* world_to_camera = nullptr);

  /// @brief clear() then draw @p mesh as layer 0.
  const RasterBuffers& render(const TriMesh& mesh);
  /// @brief clear() then draw every mesh, layer = its index in @p meshes.
  const RasterBuffers& render(const std::vector<const TriMesh*>& meshes);
  /// @brief As above with the meshes in world coordinates.
  const RasterBuffers& render(const std::vector<const TriMesh*>& meshes,
                              const Eigen::Matrix4f& world_to_camera);

  /// @brief The results of the draws since the last clear().
  const RasterBuffers& buffers() const { return buffers_; }
  /// @brief The camera the buffers are sized for.
  const PinholeCamera& camera() const { return camera_; }
  /// @brief Current options; setOptions() applies to later draws.
  const RasterOptions& options() const { return options_; }
  /// @brief Replace the options (culling, near plane) for the following draws.
  void setOptions(const RasterOptions& options) { options_ = options; }

 private:
  /// A vertex after projection.
  struct ScreenVertex {
    std::int32_t x = 0, y = 0;  ///< pixel coordinates * 256 (pixel centres at multiples)
    float inv_z = 0;            ///< 1 / z
    std::uint8_t state = 0;     ///< 0 in front of the near plane, 1 behind, 2 beyond guard
  };

  void rasterTriangle(const ScreenVertex* sv, const Eigen::Vector3f* bary_rows, std::int32_t face,
                      std::int32_t layer);
  void drawClipped(const Vec3f* cam, std::int32_t face, std::int32_t layer);
  bool projectVertex(const Vec3f& p, ScreenVertex& out) const;

  PinholeCamera camera_;
  RasterOptions options_;
  RasterBuffers buffers_;
  std::vector<ScreenVertex> screen_;  ///< per-vertex projection scratch, reused
  std::vector<Vec3f> camera_points_;  ///< transformed vertices scratch (world input only)
  int dirty_x0_, dirty_y0_, dirty_x1_, dirty_y1_;  ///< touched rectangle, inclusive
};

}  // namespace simulcap
