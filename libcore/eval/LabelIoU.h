#pragma once
/// @file LabelIoU.h
/// @brief Per-label intersection over union of two label images (e.g. rendered garment
/// labels against ground truth).
///
/// For each label l present in either image (A or B, CV_8UC1, same size):
///   IoU_l = |{A = l} n {B = l}| / |{A = l} u {B = l}|   (pixel counts),
/// listed in ascending label order; label 0 (background) is left out unless asked for.
/// mean_iou is the unweighted mean over the listed labels; with no label to list it is NaN
/// (nothing to measure: callers skip such frames).

#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

namespace simulcap {

struct LabelIoU {
  int label = 0;
  std::int64_t intersection = 0;  ///< pixels labelled l in both
  std::int64_t union_count = 0;   ///< pixels labelled l in either
  double iou = 0;                 ///< intersection / union_count
};

struct LabelIoUResult {
  std::vector<LabelIoU> labels;  ///< ascending label
  double mean_iou = 0;           ///< mean of labels[].iou; NaN when labels is empty

  /// @brief IoU of @p label, NaN if it is in neither image (or was excluded).
  double iouOf(int label) const;
};

/// @brief Per-label IoU of @p a against @p b; throws std::invalid_argument when either is
/// empty or not CV_8UC1, or their sizes differ. Non-continuous matrices (ROIs) are fine.
LabelIoUResult labelIoU(const cv::Mat& a, const cv::Mat& b, bool include_background = false);

}  // namespace simulcap
