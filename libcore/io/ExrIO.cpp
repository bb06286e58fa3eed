#include "io/ExrIO.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfTestFile.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "base/Error.h"
#include "base/Files.h"

namespace simulcap {

namespace {

/// @brief EXR channel names in the order of the cv::Mat channels (OpenCV's BGR(A)).
std::vector<std::string> channelNames(int channels, const std::string& single) {
  switch (channels) {
    case 1:
      return {single};
    case 3:
      return {"B", "G", "R"};
    case 4:
      return {"B", "G", "R", "A"};
    default:
      return {};
  }
}

/// @brief Channel names of an EXR header, in the file's (alphabetical) order.
std::vector<std::string> fileChannels(const Imf::Header& header) {
  std::vector<std::string> names;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
    names.emplace_back(it.name());
  }
  return names;
}

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

/// @brief FLOAT slices of every channel of @p image for a data window starting at (x0, y0).
Imf::FrameBuffer frameBuffer(cv::Mat& image, const std::vector<std::string>& names,
                             const Imath::Box2i& window) {
  Imf::FrameBuffer fb;
  const std::size_t xStride = image.elemSize();
  for (std::size_t c = 0; c < names.size(); ++c) {
    char* first = reinterpret_cast<char*>(image.ptr<float>(0) + c);
    fb.insert(names[c], Imf::Slice::Make(Imf::FLOAT, first, window, xStride, image.step[0]));
  }
  return fb;
}

/// @brief Throws InputError at the first NaN/Inf sample (row-major order).
void requireFinite(const cv::Mat& image, const std::filesystem::path& path) {
  const int n = image.cols * image.channels();
  for (int y = 0; y < image.rows; ++y) {
    const float* row = image.ptr<float>(y);
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(row[i])) {
        const int x = i / image.channels();
        throw InputError(
            path, "NaN or Inf at pixel (" + std::to_string(x) + ", " + std::to_string(y) + ")");
      }
    }
  }
}

}  // namespace

cv::Mat readExr(const std::filesystem::path& path, NonFinite nonFinite) {
  requireFile(path, "EXR image");
  if (!Imf::isOpenExrFile(path.c_str())) throw InputError(path, "not an OpenEXR file");
  cv::Mat image;
  try {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i window = file.header().dataWindow();
    const int width = window.max.x - window.min.x + 1;
    const int height = window.max.y - window.min.y + 1;
    if (width <= 0 || height <= 0) throw InputError(path, "empty data window");
    if (!file.isComplete()) throw InputError(path, "truncated or incomplete EXR file");

    const std::vector<std::string> present = fileChannels(file.header());
    std::vector<std::string> names;
    if (present.size() == 1) {
      names = present;
    } else if (present == std::vector<std::string>{"B", "G", "R"} ||
               present == std::vector<std::string>{"A", "B", "G", "R"}) {
      names = channelNames(static_cast<int>(present.size()), "");
    } else {
      throw InputError(path,
                       "expected one channel or R, G, B(, A); found channels " + joined(present));
    }
    image.create(height, width, CV_MAKETYPE(CV_32F, static_cast<int>(names.size())));
    file.setFrameBuffer(frameBuffer(image, names, window));
    file.readPixels(window.min.y, window.max.y);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path, std::string("corrupt EXR file (") + e.what() + ")");
  }
  if (nonFinite == NonFinite::kReject) requireFinite(image, path);
  return image;
}

void writeExr(const std::filesystem::path& path, const cv::Mat& image,
              const std::string& singleChannel) {
  const std::vector<std::string> names = channelNames(image.channels(), singleChannel);
  if (image.empty() || image.depth() != CV_32F || names.empty() || singleChannel.empty()) {
    throw std::invalid_argument("writeExr: expected a non-empty CV_32FC1/3/4 image");
  }
  cv::Mat data = image;  // shallow; the frame buffer only reads from it
  const Imath::Box2i window({0, 0}, {image.cols - 1, image.rows - 1});
  writeFileAtomic(path, [&](const std::filesystem::path& tmp) {
    Imf::Header header(image.cols, image.rows);
    header.compression() = Imf::ZIP_COMPRESSION;
    for (const std::string& n : names) header.channels().insert(n, Imf::Channel(Imf::FLOAT));
    Imf::OutputFile file(tmp.c_str(), header);
    file.setFrameBuffer(frameBuffer(data, names, window));
    file.writePixels(image.rows);
  });
}

void writeDepthExr(const std::filesystem::path& path, const cv::Mat& depth) {
  if (depth.type() != CV_32FC1) throw std::invalid_argument("writeDepthExr: expected CV_32FC1");
  writeExr(path, depth, "Z");
}

}  // namespace simulcap
