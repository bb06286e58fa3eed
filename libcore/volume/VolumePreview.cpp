#include "volume/VolumePreview.h"

#include <openvdb/openvdb.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace simulcap {

namespace {

cv::Vec3b diverging(float t) {  // t in [-1, 1]
  t = std::clamp(t, -1.0f, 1.0f);
  const float a = 1.0f - std::abs(t);
  const float r = t > 0 ? 1.0f : a, b = t < 0 ? 1.0f : a, g = a;
  return cv::Vec3b(static_cast<uchar>(255 * b), static_cast<uchar>(255 * g),
                   static_cast<uchar>(255 * r));
}

}  // namespace

cv::Mat renderVolumeSlices(const openvdb::GridBase& base, float range, int maxSide) {
  const auto* grid = dynamic_cast<const openvdb::FloatGrid*>(&base);
  if (!grid) return cv::Mat();
  const openvdb::CoordBBox box = grid->evalActiveVoxelBoundingBox();
  if (box.empty()) return cv::Mat(64, 64, CV_8UC3, cv::Scalar(40, 40, 40));
  if (range <= 0) {
    for (auto it = grid->cbeginValueOn(); it; ++it) range = std::max(range, std::abs(*it));
    if (range <= 0) range = 1;
  }
  const openvdb::Coord lo = box.min(), dim = box.dim();
  openvdb::Coord mid;
  for (int a = 0; a < 3; ++a) mid[a] = lo[a] + dim[a] / 2;
  auto accessor = grid->getConstAccessor();
  std::vector<cv::Mat> slices;
  for (int axis = 0; axis < 3; ++axis) {
    const int ua = axis == 0 ? 2 : 0, va = axis == 1 ? 2 : 1;  // image axes of this slice
    cv::Mat img(dim[va], dim[ua], CV_8UC3, cv::Scalar(40, 40, 40));
    for (int v = 0; v < dim[va]; ++v) {
      for (int u = 0; u < dim[ua]; ++u) {
        openvdb::Coord c = mid;
        c[ua] = lo[ua] + u;
        c[va] = lo[va] + v;
        float value;
        if (accessor.probeValue(c, value)) img.at<cv::Vec3b>(v, u) = diverging(value / range);
      }
    }
    const double s = static_cast<double>(maxSide) / std::max(img.cols, img.rows);
    cv::resize(img, img, cv::Size(), s, s, cv::INTER_NEAREST);
    cv::Mat padded(maxSide, maxSide, CV_8UC3, cv::Scalar(40, 40, 40));
    img.copyTo(padded(cv::Rect(0, 0, std::min(img.cols, maxSide), std::min(img.rows, maxSide))));
    slices.push_back(padded);
  }
  cv::Mat out;
  cv::hconcat(slices, out);
  return out;
}

}  // namespace simulcap
