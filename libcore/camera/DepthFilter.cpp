#include "camera/DepthFilter.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace simulcap {

namespace {

constexpr int kRangeSamples = 1024;   ///< table samples over [0, 3 sigma_m]
constexpr float kRangeCutoff = 3.0f;  ///< range kernel truncated beyond this many sigmas

}  // namespace

void bilateralFilterDepth(const cv::Mat& depth_m, cv::Mat& out, const DepthParams& params) {
  if (depth_m.type() != CV_32FC1)
    throw std::invalid_argument("bilateralFilterDepth: depth must be CV_32FC1");
  const int r = params.bilateral_radius_px;
  if (r < 0) throw std::invalid_argument("bilateralFilterDepth: bilateral_radius_px must be >= 0");
  if (!(params.bilateral_sigma_px > 0) || !(params.bilateral_sigma_m > 0)) {
    throw std::invalid_argument("bilateralFilterDepth: sigmas must be positive");
  }
  // Never read pixels already written: filter from a private copy when out aliases in.
  const cv::Mat in = (out.data == depth_m.data) ? depth_m.clone() : depth_m;
  out.create(in.size(), CV_32FC1);

  const int side = 2 * r + 1;
  std::vector<float> spatial(static_cast<std::size_t>(side) * side);
  for (int dv = -r; dv <= r; ++dv) {
    for (int du = -r; du <= r; ++du) {
      const float d2 = float(du * du + dv * dv);
      spatial[(dv + r) * side + (du + r)] =
          std::exp(-d2 / (2.0f * params.bilateral_sigma_px * params.bilateral_sigma_px));
    }
  }
  // range[k] = wr(k * step) with step = 3 sigma / kRangeSamples; index = round(|t| / step).
  std::vector<float> range(kRangeSamples + 1);
  const float step = kRangeCutoff * params.bilateral_sigma_m / kRangeSamples;
  for (int k = 0; k <= kRangeSamples; ++k) {
    const float t = k * step / params.bilateral_sigma_m;
    range[k] = std::exp(-0.5f * t * t);
  }
  const float inv_step = 1.0f / step;
  const float max_t = kRangeCutoff * params.bilateral_sigma_m;

  const int w = in.cols, h = in.rows;
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v != rows.end(); ++v) {
      const float* centre_row = in.ptr<float>(v);
      float* dst = out.ptr<float>(v);
      const int v0 = std::max(0, v - r), v1 = std::min(h - 1, v + r);
      for (int u = 0; u < w; ++u) {
        const float dp = centre_row[u];
        if (!(dp > 0)) {
          dst[u] = 0.0f;
          continue;
        }
        const int u0 = std::max(0, u - r), u1 = std::min(w - 1, u + r);
        float sum = 0.0f, weight = 0.0f;
        for (int qv = v0; qv <= v1; ++qv) {
          const float* row = in.ptr<float>(qv);
          const float* ws = spatial.data() + (qv - v + r) * side + r;  // ws[du], |du| <= r
          for (int qu = u0; qu <= u1; ++qu) {
            const float dq = row[qu];
            const float t = dq - dp;
            if (!(dq > 0) || std::abs(t) > max_t) continue;
            const float wq = ws[qu - u] * range[static_cast<int>(std::abs(t) * inv_step + 0.5f)];
            sum += wq * t;
            weight += wq;
          }
        }
        // Offsets from d_p keep a flat neighbourhood exact; weight >= 1 (the centre itself).
        dst[u] = dp + sum / weight;
      }
    }
  });
}

cv::Mat bilateralFilterDepth(const cv::Mat& depth_m, const DepthParams& params) {
  cv::Mat out;
  bilateralFilterDepth(depth_m, out, params);
  return out;
}

}  // namespace simulcap
