#pragma once
/// @file ExrIO.h
/// @brief Float images (depth in metres, error maps) as OpenEXR files with 32-bit FLOAT
/// channels and lossless ZIP compression: bit-exact round trips, atomic writes.
///
/// Channel layout: a single-channel image is one channel named "Z" (depth) or "Y" (any
/// other scalar map); 3/4-channel images are R, G, B(, A). In memory, multi-channel images
/// follow OpenCV's BGR(A) order (channel 0 = B), like PngIO and cv::imread.

#include <filesystem>
#include <string>

#include <opencv2/core/mat.hpp>

namespace simulcap {

/// @brief Whether a reader accepts NaN / Inf samples.
enum class NonFinite { kReject, kAllow };

/// @brief Reads an EXR file as CV_32FC1 (one channel, any name), CV_32FC3 (R, G, B) or
/// CV_32FC4 (R, G, B, A); HALF/UINT channels are converted to float. Throws InputError
/// naming the file when it is missing, not an OpenEXR file, corrupt or truncated, has
/// another channel layout, or (unless @p nonFinite is kAllow) holds a NaN or Inf sample
/// ("NaN or Inf at pixel (x, y)", the first one in row-major order).
cv::Mat readExr(const std::filesystem::path& path, NonFinite nonFinite = NonFinite::kReject);

/// @brief Writes a CV_32FC1/3/4 image atomically. A single channel is named
/// @p singleChannel ("Y" by default, "Z" for depth); 3/4 channels are B,G,R(,A) in memory
/// and stored as R, G, B(, A). Values are written as they are (NaN included).
/// Throws std::invalid_argument for another image type or an empty image.
void writeExr(const std::filesystem::path& path, const cv::Mat& image,
              const std::string& singleChannel = "Y");

/// @brief writeExr() of a CV_32FC1 depth map (metres, 0 = no measurement) as channel "Z".
void writeDepthExr(const std::filesystem::path& path, const cv::Mat& depth);

}  // namespace simulcap
