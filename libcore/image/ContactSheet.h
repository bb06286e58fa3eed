#pragma once
/// @file ContactSheet.h
/// @brief A grid of captioned thumbnails in one image: the preview PNG that
/// simulcap-inspect writes and every stage can write beside its artifact.

#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace simulcap {

/// @brief One grid cell: an 8-bit image (1 or 3 channels; empty = a grey "n/a" cell) and
/// a short caption drawn under it.
struct SheetCell {
  cv::Mat image;
  std::string caption;
  bool nearest = false;  ///< resample without blending (label maps)
};

struct ContactSheetOptions {
  int columns = 4;
  int thumbWidth = 160;  ///< cell image area, pixels; images keep their aspect ratio
  int thumbHeight = 120;
  int padding = 4;
  std::string title;  ///< optional line at the top
};

/// @brief Lays out @p cells row by row (CV_8UC3 BGR, dark grey background, white text).
cv::Mat composeContactSheet(const std::vector<SheetCell>& cells,
                            const ContactSheetOptions& options = {});

}  // namespace simulcap
