#include "io/TumImport.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>

#include <opencv2/core.hpp>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Log.h"
#include "io/PngIO.h"

namespace simulcap {

namespace {

/// @brief Whitespace-separated fields of the non-comment lines of @p file, with line numbers.
std::vector<std::pair<int, std::vector<std::string>>> readFields(const fs::path& file) {
  std::istringstream in(readTextFile(file));
  std::vector<std::pair<int, std::vector<std::string>>> lines;
  std::string line;
  for (int lineNo = 1; std::getline(in, line); ++lineNo) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream fields(line);
    std::vector<std::string> f;
    for (std::string w; fields >> w;) f.push_back(w);
    lines.emplace_back(lineNo, std::move(f));
  }
  return lines;
}

double parseTime(const std::string& text, const fs::path& file, int lineNo) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || !std::isfinite(v)) {
    throw InputError(file, "line " + std::to_string(lineNo) + ": \"" + text +
                               "\" is not a timestamp in seconds");
  }
  return v;
}

std::string firstFolder(const std::string& file) {
  const fs::path p(file);
  return p.begin() == p.end() ? "" : p.begin()->string();
}

void requireIncreasingDepthTimes(const std::vector<TumFrame>& frames, const fs::path& file) {
  for (std::size_t i = 1; i < frames.size(); ++i) {
    if (!(frames[i].depthTime > frames[i - 1].depthTime)) {
      throw InputError(file, frames[i - 1].depthFile + " and " + frames[i].depthFile +
                                 " have the same depth time; times must be distinct");
    }
  }
}

}  // namespace

std::optional<PinholeCamera> tumPreset(const std::string& name) {
  // https://cvg.cit.tum.de/data/datasets/rgbd-dataset/file_formats (colour camera).
  auto make = [](double fx, double fy, double cx, double cy) {
    PinholeCamera k;
    k.width = 640;
    k.height = 480;
    k.fx = fx;
    k.fy = fy;
    k.cx = cx;
    k.cy = cy;
    return k;
  };
  if (name == "ros") return make(525.0, 525.0, 319.5, 239.5);
  if (name == "fr1") return make(517.3, 516.5, 318.6, 255.3);
  if (name == "fr2") return make(520.9, 521.0, 325.1, 249.7);
  if (name == "fr3") return make(535.4, 539.2, 320.1, 247.6);
  return std::nullopt;
}

std::vector<TumEntry> readTumList(const fs::path& file) {
  std::vector<TumEntry> entries;
  for (const auto& [lineNo, f] : readFields(file)) {
    if (f.size() != 2) {
      throw InputError(file,
                       "line " + std::to_string(lineNo) + ": expected \"timestamp filename\"");
    }
    entries.push_back({parseTime(f[0], file, lineNo), f[1]});
  }
  std::stable_sort(entries.begin(), entries.end(),
                   [](const TumEntry& a, const TumEntry& b) { return a.time < b.time; });
  for (std::size_t i = 1; i < entries.size(); ++i) {
    if (entries[i].time == entries[i - 1].time) {
      throw InputError(
          file, entries[i - 1].file + " and " + entries[i].file + " have the same timestamp");
    }
  }
  return entries;
}

std::vector<TumFrame> readTumAssociations(const fs::path& file) {
  std::vector<TumFrame> frames;
  for (const auto& [lineNo, f] : readFields(file)) {
    if (f.size() != 4) {
      throw InputError(file, "line " + std::to_string(lineNo) +
                                 ": expected \"t_rgb rgb/x.png t_depth depth/y.png\"");
    }
    TumFrame fr{parseTime(f[0], file, lineNo), f[1], parseTime(f[2], file, lineNo), f[3]};
    // associate.py writes its first argument first; accept depth-first files too.
    if (firstFolder(fr.rgbFile) == "depth" && firstFolder(fr.depthFile) == "rgb") {
      std::swap(fr.rgbTime, fr.depthTime);
      std::swap(fr.rgbFile, fr.depthFile);
    }
    frames.push_back(std::move(fr));
  }
  std::stable_sort(frames.begin(), frames.end(),
                   [](const TumFrame& a, const TumFrame& b) { return a.depthTime < b.depthTime; });
  requireIncreasingDepthTimes(frames, file);
  return frames;
}

std::vector<TumFrame> associateTum(const std::vector<TumEntry>& rgb,
                                   const std::vector<TumEntry>& depth, double maxDt) {
  // Candidates within maxDt (both lists are sorted by time), then greedy by difference.
  std::vector<std::tuple<double, std::size_t, std::size_t>> candidates;
  std::size_t lo = 0;
  for (std::size_t r = 0; r < rgb.size(); ++r) {
    while (lo < depth.size() && depth[lo].time <= rgb[r].time - maxDt) ++lo;
    for (std::size_t d = lo; d < depth.size() && depth[d].time < rgb[r].time + maxDt; ++d) {
      const double diff = std::abs(rgb[r].time - depth[d].time);
      if (diff < maxDt) candidates.emplace_back(diff, r, d);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<bool> rgbUsed(rgb.size(), false), depthUsed(depth.size(), false);
  std::vector<TumFrame> frames;
  for (const auto& [diff, r, d] : candidates) {
    if (rgbUsed[r] || depthUsed[d]) continue;
    rgbUsed[r] = depthUsed[d] = true;
    frames.push_back({rgb[r].time, rgb[r].file, depth[d].time, depth[d].file});
  }
  std::sort(frames.begin(), frames.end(),
            [](const TumFrame& a, const TumFrame& b) { return a.depthTime < b.depthTime; });
  return frames;
}

TumFolder openTumFolder(const fs::path& dir, double maxDt, const fs::path& associations) {
  requireDirectory(dir, "TUM RGB-D folder");
  TumFolder tum;
  tum.dir = dir;
  fs::path assoc = associations;
  if (assoc.empty()) {
    for (const char* name : {"associations.txt", "associate.txt"}) {
      if (fs::exists(dir / name)) {
        assoc = dir / name;
        break;
      }
    }
  }
  fs::path listFile;
  if (!assoc.empty()) {
    tum.frames = readTumAssociations(assoc);
    tum.source = assoc.filename().string();
    listFile = assoc;
  } else {
    const auto rgb = readTumList(dir / "rgb.txt");
    const auto depth = readTumList(dir / "depth.txt");
    tum.frames = associateTum(rgb, depth, maxDt);
    tum.source = "rgb.txt + depth.txt";
    tum.unmatchedRgb = static_cast<int>(rgb.size() - tum.frames.size());
    tum.unmatchedDepth = static_cast<int>(depth.size() - tum.frames.size());
    listFile = dir / "depth.txt";
  }
  if (tum.frames.empty()) {
    throw InputError(listFile, "no colour/depth pair (timestamps within " + std::to_string(maxDt) +
                                   " s); try a larger --max-dt");
  }
  for (const auto& f : tum.frames) {
    requireFile(dir / f.rgbFile, "TUM colour image");
    requireFile(dir / f.depthFile, "TUM depth image");
  }
  return tum;
}

double tumFrameRate(const TumFolder& tum) {
  if (tum.frames.size() < 2) return 30.0;
  std::vector<double> dt;
  for (std::size_t i = 1; i < tum.frames.size(); ++i) {
    dt.push_back(tum.frames[i].depthTime - tum.frames[i - 1].depthTime);
  }
  const std::size_t mid = dt.size() / 2;
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(mid), dt.end());
  double median = dt[mid];
  if (dt.size() % 2 == 0) {
    median = 0.5 * (median +
                    *std::max_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return 1.0 / median;
}

cv::Size tumImageSize(const TumFolder& tum) {
  return readDepthPng(tum.dir / tum.frames.front().depthFile).size();
}

int importTum(const TumFolder& tum, RgbdSequenceWriter& writer) {
  const PinholeCamera& k = writer.camera().intrinsics;
  const int n = static_cast<int>(tum.frames.size());
  Progress progress("convert", n);
  int written = 0;
  for (int i = 0; i < n; ++i) {
    if (writer.hasFrame(i)) {
      progress.tick();
      continue;
    }
    const fs::path depthPath = tum.dir / tum.frames[i].depthFile;
    const fs::path colorPath = tum.dir / tum.frames[i].rgbFile;
    const cv::Mat depth = readDepthPng(depthPath);
    if (depth.cols != k.width || depth.rows != k.height) {
      throw InputError(depthPath, "depth is " + std::to_string(depth.cols) + "x" +
                                      std::to_string(depth.rows) +
                                      " but the first depth image is " + std::to_string(k.width) +
                                      "x" + std::to_string(k.height));
    }
    if (cv::countNonZero(depth) == 0) {
      throw InputError(depthPath, "no valid depth pixel (all zero); remove its line to skip it");
    }
    const cv::Mat color = readColorPng(colorPath);
    if (color.size() != depth.size()) {
      throw InputError(colorPath,
                       "colour/depth size mismatch: colour is " + std::to_string(color.cols) + "x" +
                           std::to_string(color.rows) + ", depth (" + tum.frames[i].depthFile +
                           ") is " + std::to_string(depth.cols) + "x" + std::to_string(depth.rows));
    }
    writer.writeFrame(i, color, depth);
    ++written;
    progress.tick();
  }
  std::vector<double> times;
  for (const auto& f : tum.frames) times.push_back(f.depthTime);
  writer.writeTimestamps(times);
  return written;
}

}  // namespace simulcap
