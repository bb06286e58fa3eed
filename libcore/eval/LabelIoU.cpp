#include "eval/LabelIoU.h"

#include <array>
#include <limits>
#include <stdexcept>
#include <string>

namespace simulcap {
namespace {

std::string describe(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows) + " type " +
         std::to_string(m.type());
}

}  // namespace

double LabelIoUResult::iouOf(int label) const {
  for (const LabelIoU& l : labels) {
    if (l.label == label) return l.iou;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

LabelIoUResult labelIoU(const cv::Mat& a, const cv::Mat& b, bool include_background) {
  if (a.empty() || b.empty()) throw std::invalid_argument("labelIoU: empty label image");
  if (a.type() != CV_8UC1 || b.type() != CV_8UC1) {
    throw std::invalid_argument("labelIoU: label images must be CV_8UC1 (got " + describe(a) +
                                " and " + describe(b) + ")");
  }
  if (a.size() != b.size()) {
    throw std::invalid_argument("labelIoU: size mismatch, " + describe(a) + " vs " + describe(b));
  }
  // Pixel counts per label in A, in B, and in both: |A u B| = |A| + |B| - |A n B|.
  std::array<std::int64_t, 256> count_a{}, count_b{}, both{};
  for (int y = 0; y < a.rows; ++y) {
    const std::uint8_t* ra = a.ptr<std::uint8_t>(y);
    const std::uint8_t* rb = b.ptr<std::uint8_t>(y);
    for (int x = 0; x < a.cols; ++x) {
      ++count_a[ra[x]];
      ++count_b[rb[x]];
      if (ra[x] == rb[x]) ++both[ra[x]];
    }
  }
  LabelIoUResult out;
  double sum = 0;
  for (int l = include_background ? 0 : 1; l < 256; ++l) {
    const std::int64_t uni = count_a[l] + count_b[l] - both[l];
    if (uni == 0) continue;
    out.labels.push_back({l, both[l], uni, double(both[l]) / double(uni)});
    sum += out.labels.back().iou;
  }
  out.mean_iou = out.labels.empty() ? std::numeric_limits<double>::quiet_NaN()
                                    : sum / double(out.labels.size());
  return out;
}

}  // namespace simulcap
