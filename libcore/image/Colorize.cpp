#include "image/Colorize.h"

#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace simulcap {

cv::Mat colorizeDepth(const cv::Mat& depthMetres, const DepthColorRange& range) {
  if (depthMetres.type() != CV_32FC1) throw std::invalid_argument("colorizeDepth: need CV_32FC1");
  if (!(range.farM > range.nearM)) throw std::invalid_argument("colorizeDepth: empty range");
  // Levels 1..255 span the range; level 0 marks "no measurement" and is painted black.
  cv::Mat levels(depthMetres.size(), CV_8UC1);
  const float scale = 254.0f / (range.farM - range.nearM);
  for (int y = 0; y < depthMetres.rows; ++y) {
    const float* in = depthMetres.ptr<float>(y);
    unsigned char* out = levels.ptr<unsigned char>(y);
    for (int x = 0; x < depthMetres.cols; ++x) {
      const float z = in[x];
      if (!(z > 0) || !std::isfinite(z)) {
        out[x] = 0;
        continue;
      }
      const float t = std::min(std::max((z - range.nearM) * scale, 0.0f), 254.0f);
      out[x] = static_cast<unsigned char>(1.0f + std::lround(t));
    }
  }
  cv::Mat color;
  cv::applyColorMap(levels, color, cv::COLORMAP_TURBO);
  color.setTo(cv::Scalar(0, 0, 0), levels == 0);
  return color;
}

cv::Mat colorizeDepthRaw(const cv::Mat& depth16, double depthScale, const DepthColorRange& range) {
  if (depth16.type() != CV_16UC1) throw std::invalid_argument("colorizeDepthRaw: need CV_16UC1");
  cv::Mat metres;
  depth16.convertTo(metres, CV_32F, 1.0 / depthScale);
  return colorizeDepth(metres, range);
}

cv::Vec3b labelColor(int value) {
  switch (value) {
    case 0:
      return {0, 0, 0};  // background
    case 1:
      return {40, 40, 220};  // upper cloth: red
    case 2:
      return {200, 110, 30};  // lower cloth: blue
    case 3:
      return {150, 190, 235};  // skin: beige
    default:
      return {255, 0, 255};  // not a label: magenta
  }
}

cv::Mat colorizeLabels(const cv::Mat& labels) {
  if (labels.type() != CV_8UC1) throw std::invalid_argument("colorizeLabels: need CV_8UC1");
  cv::Mat lut(1, 256, CV_8UC3);
  for (int v = 0; v < 256; ++v) lut.at<cv::Vec3b>(0, v) = labelColor(v);
  cv::Mat color;
  cv::Mat labels3;
  cv::cvtColor(labels, labels3, cv::COLOR_GRAY2BGR);
  cv::LUT(labels3, lut, color);
  return color;
}

}  // namespace simulcap
