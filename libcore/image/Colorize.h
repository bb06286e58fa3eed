#pragma once
/// @file Colorize.h
/// @brief False-colour previews with fixed colormaps and ranges, so that images from
/// different frames, stages and runs compare at a glance.

#include <opencv2/core/mat.hpp>

namespace simulcap {

/// @brief Depth range of the preview colormap, metres (turbo: near = blue, far = red).
struct DepthColorRange {
  float nearM = 0.3f;  ///< the sensor's minimum range
  float farM = 4.0f;   ///< beyond the subject
};

/// @brief Colours depth in metres (CV_32FC1; 0 or non-finite = no measurement, drawn
/// black) with the turbo colormap over @p range (values outside are clamped). CV_8UC3 BGR.
cv::Mat colorizeDepth(const cv::Mat& depthMetres, const DepthColorRange& range = {});

/// @brief As colorizeDepth() for raw depth (CV_16UC1) with @p depthScale units per metre.
cv::Mat colorizeDepthRaw(const cv::Mat& depth16, double depthScale,
                         const DepthColorRange& range = {});

/// @brief BGR colour of label @p value in colorizeLabels(): 0 background black, 1 upper
/// cloth red, 2 lower cloth blue, 3 skin beige; anything else magenta (invalid).
cv::Vec3b labelColor(int value);

/// @brief Colours an 8-bit label map (CV_8UC1) with labelColor(). CV_8UC3 BGR.
cv::Mat colorizeLabels(const cv::Mat& labels);

}  // namespace simulcap
