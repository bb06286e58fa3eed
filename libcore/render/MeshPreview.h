#pragma once
/// @file MeshPreview.h
/// @brief Shaded turntable views of meshes for preview PNGs (stages, simulcap-preview).

#include <vector>

#include <opencv2/core/mat.hpp>

#include "mesh/TriMesh.h"

namespace simulcap {

struct MeshPreviewOptions {
  int width = 360;  ///< pixels per view
  int height = 480;
  int views = 3;  ///< evenly spaced around the vertical axis; view 0 = the input camera's
                  ///< viewing direction (meshes are in OpenCV camera coordinates, y down)
  /// Box to frame (min, max); empty (min > max) = the meshes' bounding box. Give several
  /// renders the same box to compare sizes between them.
  Vec3f frameMin = Vec3f::Constant(1.0f);
  Vec3f frameMax = Vec3f::Constant(-1.0f);
};

/// @brief Per-value colours for a vertex-coloured preview: @p values mapped linearly from
/// [@p lo, @p hi] (clamped) onto OpenCV's turbo colour map (blue low, red high); NaN grey.
std::vector<Rgb8> valueColors(const std::vector<float>& values, float lo, float hi);

/// @brief Renders @p meshes (one z-buffer, mesh k drawn as layer k) side by side from
/// @p options.views directions around the common bounding box's vertical axis. Vertex
/// colours are used when present, else a fixed colour per mesh; Lambertian shading with a
/// headlight. CV_8UC3 BGR, dark background. Empty meshes are skipped.
cv::Mat renderMeshPreview(const std::vector<const TriMesh*>& meshes,
                          const MeshPreviewOptions& options = {});

}  // namespace simulcap
