#include "scene/PersonMask.h"

#include <opencv2/imgproc.hpp>
#include <cmath>
#include <map>
#include <stdexcept>
#include <vector>

#include "base/Error.h"
#include "config/Config.h"

namespace simulcap {

namespace {

/// @brief Labels the 4-connected components of the candidates (@p candidate non-zero)
/// whose neighbouring depths differ by at most @p jump; returns the label image (CV_32SC1,
/// -1 = not a candidate) and the pixel count per label. Hand-written: OpenCV's connected
/// components take a binary image and have no depth-continuity predicate.
std::vector<int> depthComponents(const cv::Mat& depthM, const cv::Mat& candidate, float jump,
                                 cv::Mat& labels) {
  const int w = depthM.cols, h = depthM.rows;
  labels.create(h, w, CV_32SC1);
  labels.setTo(-1);
  std::vector<int> sizes;
  std::vector<int> stack;
  for (int start = 0; start < w * h; ++start) {
    if (!candidate.data[start] || labels.ptr<int>()[start] >= 0) continue;
    const int label = static_cast<int>(sizes.size());
    int count = 0;
    stack.assign(1, start);
    labels.ptr<int>()[start] = label;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      ++count;
      const int u = i % w, v = i / w;
      const float z = depthM.ptr<float>()[i];
      const int next[4] = {u > 0 ? i - 1 : -1, u + 1 < w ? i + 1 : -1, v > 0 ? i - w : -1,
                           v + 1 < h ? i + w : -1};
      for (int j : next) {
        if (j < 0 || !candidate.data[j] || labels.ptr<int>()[j] >= 0) continue;
        if (std::abs(depthM.ptr<float>()[j] - z) > jump) continue;
        labels.ptr<int>()[j] = label;
        stack.push_back(j);
      }
    }
    sizes.push_back(count);
  }
  return sizes;
}

}  // namespace

Eigen::Vector3d personCentroid(const cv::Mat& depthM, const cv::Mat& mask, const PinholeCamera& k) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int v = 0; v < depthM.rows; ++v)
    for (int u = 0; u < depthM.cols; ++u) {
      const float z = depthM.at<float>(v, u);
      if (mask.at<std::uint8_t>(v, u) && z > 0) sum += k.backProject(float(u), float(v), z).cast<double>(), ++n;
    }
  if (n == 0) throw std::runtime_error("no person: the mask holds no pixel with depth");
  return sum / n;
}

PersonMaskParams PersonMaskParams::fromConfig(const Config& config) {
  PersonMaskParams p;
  p.minDepthM = config.get<float>("depth.min_m");
  p.maxDepthM = config.get<float>("depth.max_m");
  p.floorClearanceM = config.get<double>("person.floor_clearance_m");
  p.depthJumpM = config.get<double>("person.depth_jump_m");
  p.minPixels = config.get<int>("person.min_pixels");
  p.attachGapM = config.get<double>("person.attach_gap_m");
  p.attachRadiusPx = config.get<int>("person.attach_radius_px");
  p.minPartPx = config.get<int>("person.min_part_px");
  p.fillHolesPx = config.get<int>("person.fill_holes_px");
  p.rimPx = config.get<int>("person.rim_px");
  const std::string problem = p.validate();
  if (!problem.empty()) throw UsageError("config: " + problem);
  return p;
}

std::string PersonMaskParams::validate() const {
  if (!(minDepthM >= 0) || !(maxDepthM > minDepthM) || !std::isfinite(maxDepthM)) {
    return "depth.min_m and depth.max_m must satisfy 0 <= min_m < max_m";
  }
  if (!(floorClearanceM >= 0) || !std::isfinite(floorClearanceM)) {
    return "person.floor_clearance_m must be >= 0";
  }
  if (!(depthJumpM > 0) || !std::isfinite(depthJumpM)) return "person.depth_jump_m must be > 0";
  if (minPixels < 1) return "person.min_pixels must be >= 1";
  if (!(attachGapM >= 0) || !std::isfinite(attachGapM)) return "person.attach_gap_m must be >= 0";
  if (attachRadiusPx < 1) return "person.attach_radius_px must be >= 1";
  if (minPartPx < 1) return "person.min_part_px must be >= 1";
  if (fillHolesPx < 0) return "person.fill_holes_px must be >= 0";
  if (rimPx < 0) return "person.rim_px must be >= 0";
  return "";
}

PersonMask personMask(const cv::Mat& depthM, const PinholeCamera& camera, const FloorPlane& floor,
                      const PersonMaskParams& p) {
  if (depthM.type() != CV_32FC1 || depthM.cols != camera.width || depthM.rows != camera.height ||
      !depthM.isContinuous()) {
    throw std::invalid_argument("personMask: the depth must be continuous CV_32FC1 metres of "
                                "the camera's size");
  }
  if (const std::string problem = p.validate(); !problem.empty()) {
    throw std::invalid_argument("personMask: " + problem);
  }
  PersonMask out;
  const int w = depthM.cols, h = depthM.rows;
  cv::Mat candidate(h, w, CV_8UC1, cv::Scalar(0));
  cv::Mat floorMask(h, w, CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < h; ++v) {
    const float* z = depthM.ptr<float>(v);
    std::uint8_t* c = candidate.ptr<std::uint8_t>(v);
    for (int u = 0; u < w; ++u) {
      if (!(z[u] >= p.minDepthM && z[u] <= p.maxDepthM)) continue;
      const Eigen::Vector3d q = camera.backProject(float(u), float(v), z[u]).cast<double>();
      if (floor.height(q) <= p.floorClearanceM) {  // floor, or below it
        ++out.floorPx;
        floorMask.at<std::uint8_t>(v, u) = 255;
        continue;
      }
      c[u] = 1;
    }
  }
  cv::Mat labels;
  const std::vector<int> sizes =
      depthComponents(depthM, candidate, static_cast<float>(p.depthJumpM), labels);
  int person = -1;
  for (int l = 0; l < static_cast<int>(sizes.size()); ++l) {
    if (person < 0 || sizes[l] > sizes[person]) person = l;
  }
  // Parts half hidden behind the person's front (a far arm or leg) are components of their
  // own behind a depth step: those of at least minPartPx pixels join when they come within
  // attachRadiusPx pixels of the person across a step of at most attachGapM (transitively;
  // smaller ones are flying pixels).
  std::vector<std::uint8_t> inPerson(sizes.size(), 0);
  if (person >= 0) {
    std::map<std::pair<int, int>, float> gaps;  // component pair -> smallest depth step
    auto pair = [&](int i, int j) {
      const int a = labels.ptr<int>()[i], b = labels.ptr<int>()[j];
      if (a < 0 || b < 0 || a == b) return;
      const float g = std::abs(depthM.ptr<float>()[i] - depthM.ptr<float>()[j]);
      auto [it, fresh] = gaps.try_emplace({std::min(a, b), std::max(a, b)}, g);
      if (!fresh) it->second = std::min(it->second, g);
    };
    const int R = p.attachRadiusPx;
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        if (labels.ptr<int>()[v * w + u] < 0) continue;
        for (int dv = 0; dv <= R; ++dv)
          for (int du = -R; du <= R; ++du) {
            if ((dv == 0 && du <= 0) || u + du < 0 || u + du >= w || v + dv >= h) continue;
            pair(v * w + u, (v + dv) * w + u + du);
          }
      }
    inPerson[person] = 1;
    for (bool grew = true; grew;) {
      grew = false;
      for (const auto& [ab, g] : gaps) {
        if (g > p.attachGapM || inPerson[ab.first] == inPerson[ab.second]) continue;
        if (std::min(sizes[ab.first], sizes[ab.second]) < p.minPartPx) continue;
        inPerson[ab.first] = inPerson[ab.second] = 1;
        grew = true;
      }
    }
  }
  out.componentPx = person < 0 ? 0 : sizes[person];
  if (out.componentPx < p.minPixels) {
    throw std::runtime_error("no person: the largest connected depth component has " +
                             std::to_string(out.componentPx) + " pixels (person.min_pixels = " +
                             std::to_string(p.minPixels) + ")");
  }
  out.mask = cv::Mat(h, w, CV_8UC1, cv::Scalar(0));
  for (int i = 0; i < w * h; ++i) {
    const int l = labels.ptr<int>()[i];
    if (l >= 0 && inPerson[l]) out.mask.data[i] = 255;
  }
  const cv::Mat missing = depthM == 0.0f;

  // Enclosed holes of missing depth.
  if (p.fillHolesPx > 0) {
    cv::Mat holeLabels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(~out.mask, holeLabels, stats, centroids, 4);
    std::vector<int> missingCount(n, 0);
    for (int i = 0; i < w * h; ++i) {
      if (missing.data[i]) ++missingCount[holeLabels.ptr<int>()[i]];
    }
    std::vector<std::uint8_t> fill(n, 0);
    for (int l = 1; l < n; ++l) {
      const int x = stats.at<int>(l, cv::CC_STAT_LEFT), y = stats.at<int>(l, cv::CC_STAT_TOP);
      const int bw = stats.at<int>(l, cv::CC_STAT_WIDTH), bh = stats.at<int>(l, cv::CC_STAT_HEIGHT);
      const int area = stats.at<int>(l, cv::CC_STAT_AREA);
      const bool border = x == 0 || y == 0 || x + bw == w || y + bh == h;
      fill[l] = !border && area <= p.fillHolesPx && missingCount[l] == area;
    }
    for (int i = 0; i < w * h; ++i) {
      if (!out.mask.data[i] && fill[holeLabels.ptr<int>()[i]]) {
        out.mask.data[i] = 255;
        ++out.filledPx;
      }
    }
  }
  // The rim: rimPx rings of non-floor pixels around the silhouette (missing at grazing
  // incidence, or moved to the background by lateral noise and mixed pixels).
  const cv::Mat cross = cv::getStructuringElement(cv::MORPH_CROSS, cv::Size(3, 3));
  for (int r = 0; r < p.rimPx; ++r) {
    cv::Mat grown;
    cv::dilate(out.mask, grown, cross);
    const cv::Mat added = grown & ~out.mask & ~floorMask;
    out.filledPx += cv::countNonZero(added);
    out.mask |= added;
  }
  return out;
}

void dropNearFloor(cv::Mat& depthM, const PinholeCamera& camera, const FloorPlane& floor, double clearanceM) {
  if (depthM.type() != CV_32FC1) throw std::invalid_argument("dropNearFloor: depth must be CV_32FC1");
  for (int v = 0; v < depthM.rows; ++v) {
    for (int u = 0; u < depthM.cols; ++u) {
      float& d = depthM.at<float>(v, u);
      if (!(d > 0.0f)) continue;
      const Eigen::Vector3d p((u - camera.cx) / camera.fx * d, (v - camera.cy) / camera.fy * d, d);
      if (floor.height(p) < clearanceM) d = 0.0f;
    }
  }
}

}  // namespace simulcap
