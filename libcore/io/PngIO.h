#pragma once
/// @file PngIO.h
/// @brief 8- and 16-bit PNG images through OpenCV, validated on read, atomic on write.
/// Colour images are held in OpenCV's BGR order in memory and stored as RGB PNG.

#include <filesystem>

#include <opencv2/core/mat.hpp>

namespace simulcap {

/// @brief 16-bit single-channel depth PNG (CV_16UC1). InputError if missing, truncated,
/// corrupt, 8-bit or multi-channel.
cv::Mat readDepthPng(const std::filesystem::path& path);

/// @brief 8-bit colour PNG as CV_8UC3 BGR (grey is expanded). InputError as above, also for
/// 16-bit colour.
cv::Mat readColorPng(const std::filesystem::path& path);

/// @brief 8-bit single-channel PNG (label maps). InputError as above.
cv::Mat readLabelPng(const std::filesystem::path& path);

/// @brief Writes an 8-bit (1 or 3 channel BGR) or 16-bit single-channel image atomically.
void writePng(const std::filesystem::path& path, const cv::Mat& image);

}  // namespace simulcap
