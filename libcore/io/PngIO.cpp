#include "io/PngIO.h"

#include <array>
#include <cstring>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "base/Error.h"
#include "base/Files.h"

namespace simulcap {

namespace {

/// @brief Reads a PNG unchanged after checking its signature and that it ends with an IEND
/// chunk: OpenCV may decode a truncated file into a partly black image without an error.
cv::Mat readPngChecked(const std::filesystem::path& path) {
  requireFile(path, "PNG image");
  std::ifstream in(path, std::ios::binary);
  std::array<unsigned char, 8> sig{};
  in.read(reinterpret_cast<char*>(sig.data()), sig.size());
  static const unsigned char kSig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!in || std::memcmp(sig.data(), kSig, 8) != 0) throw InputError(path, "not a PNG file");
  in.seekg(-12, std::ios::end);
  std::array<char, 12> tail{};
  in.read(tail.data(), tail.size());
  if (!in || std::memcmp(tail.data() + 4, "IEND", 4) != 0) {
    throw InputError(path, "truncated PNG (no IEND chunk at the end)");
  }
  cv::Mat img = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (img.empty()) throw InputError(path, "corrupt PNG (cannot be decoded)");
  return img;
}

std::string describe(const cv::Mat& m) {
  const int bits = m.depth() == CV_16U ? 16 : m.depth() == CV_8U ? 8 : 0;
  return std::to_string(bits) + "-bit, " + std::to_string(m.channels()) + " channel(s)";
}

}  // namespace

cv::Mat readDepthPng(const std::filesystem::path& path) {
  cv::Mat img = readPngChecked(path);
  if (img.depth() != CV_16U || img.channels() != 1) {
    throw InputError(path,
                     "depth must be a 16-bit single-channel PNG (found " + describe(img) + ")");
  }
  return img;
}

cv::Mat readColorPng(const std::filesystem::path& path) {
  cv::Mat img = readPngChecked(path);
  if (img.depth() != CV_8U) {
    throw InputError(path, "colour must be an 8-bit PNG (found " + describe(img) + ")");
  }
  if (img.channels() == 1) cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
  if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
  return img;
}

cv::Mat readLabelPng(const std::filesystem::path& path) {
  cv::Mat img = readPngChecked(path);
  if (img.depth() != CV_8U || img.channels() != 1) {
    throw InputError(path,
                     "labels must be an 8-bit single-channel PNG (found " + describe(img) + ")");
  }
  return img;
}

void writePng(const std::filesystem::path& path, const cv::Mat& image) {
  const bool ok8 = image.depth() == CV_8U &&
                   (image.channels() == 1 || image.channels() == 3 || image.channels() == 4);
  const bool ok16 = image.depth() == CV_16U && image.channels() == 1;
  if (!ok8 && !ok16) throw std::invalid_argument("writePng: unsupported image type");
  writeFileAtomic(path, [&](const std::filesystem::path& tmp) {
    if (!cv::imwrite(tmp.string(), image, {cv::IMWRITE_PNG_COMPRESSION, 3})) {
      throw std::runtime_error("cannot write PNG " + tmp.string());
    }
  });
}

}  // namespace simulcap
