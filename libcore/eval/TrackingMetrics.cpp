#include "eval/TrackingMetrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace simulcap {

double bodyFrontShare(const std::vector<double>& v, const cv::Mat& depth, const PinholeCamera& k,
                      double marginM, int* projected) {
  if (depth.type() != CV_32FC1 || depth.cols != k.width || depth.rows != k.height) {
    throw std::invalid_argument("bodyFrontShare: depth must be CV_32FC1 of the camera's size");
  }
  int seen = 0, front = 0;
  for (std::size_t i = 0; i + 2 < v.size(); i += 3) {
    const double z = v[i + 2];
    if (!(z > 0)) continue;
    const long u = std::lround(k.fx * v[i] / z + k.cx), r = std::lround(k.fy * v[i + 1] / z + k.cy);
    if (u < 0 || r < 0 || u >= k.width || r >= k.height) continue;
    const float zc = depth.at<float>(static_cast<int>(r), static_cast<int>(u));
    if (!(zc > 0)) continue;
    ++seen;
    front += z < zc - marginM;
  }
  if (projected) *projected = seen;
  return seen ? double(front) / seen : 0.0;
}

TrackLosses trackLosses(const std::vector<double>& mpjpeMm, double lostMm, int maxRun) {
  TrackLosses t;
  int run = 0;
  auto close = [&] {
    if (run > maxRun) ++t.unrecoveredRuns;
    run = 0;
  };
  for (double e : mpjpeMm) {
    if (e > lostMm) {
      ++t.lostFrames;
      t.longestRun = std::max(t.longestRun, ++run);
    } else {
      close();
    }
  }
  close();
  return t;
}

}  // namespace simulcap
