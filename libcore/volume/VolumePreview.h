#pragma once
/// @file VolumePreview.h
/// @brief Preview images of scalar volumes (TSDF, label frequencies) for preview PNGs.

#include <openvdb/Grid.h>
#include <opencv2/core/mat.hpp>

namespace simulcap {

/// @brief Three axis-aligned slices (x, y, z) through the centre of the active bounding box
/// of a float grid, side by side, values mapped with a diverging colormap over
/// [-range, range] (blue negative, white zero, red positive; inactive voxels dark grey).
/// @p range <= 0 picks the largest absolute active value. CV_8UC3 BGR; an empty image
/// when @p grid is not a float grid.
cv::Mat renderVolumeSlices(const openvdb::GridBase& grid, float range = 0.0f, int maxSide = 320);

}  // namespace simulcap
