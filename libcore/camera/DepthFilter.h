#pragma once
/// @file DepthFilter.h
/// @brief Edge-preserving bilateral filter for depth images that ignores missing depth.
///
/// For every pixel p with a measurement d_p > 0, over the square window |du|, |dv| <= radius:
///   out(p) = sum_q ws(q - p) wr(d_q - d_p) d_q / sum_q ws(q - p) wr(d_q - d_p),
///   ws(x) = exp(-|x|^2 / (2 sigma_px^2)),   wr(t) = exp(-t^2 / (2 sigma_m^2)) for |t| <= 3
///   sigma_m,
///                                             wr(t) = 0 beyond (truncated range kernel),
/// where only neighbours q with d_q > 0 take part. Pixels without a measurement stay 0, and a
/// depth step larger than 3 sigma_m is not smeared at all (the far side has zero weight).
///
/// Hand-written rather than cv::bilateralFilter, which would treat 0 as a depth and blend
/// missing pixels into their neighbours. The range kernel is tabulated (1024 samples over
/// [0, 3 sigma_m], nearest sample: relative weight error < 0.3%) to avoid an exp per tap.

#include "camera/DepthImage.h"

namespace simulcap {

/// @brief Bilateral filter of @p depth_m (CV_32FC1, metres, 0 = none) into @p out (same
/// size and type; @p out may alias the input). Uses params.bilateral_radius_px,
/// bilateral_sigma_px and bilateral_sigma_m. Parallel over rows (TBB); each output pixel
/// is computed by one fixed sequence of operations, so the result does not depend on the
/// thread count.
void bilateralFilterDepth(const cv::Mat& depth_m, cv::Mat& out, const DepthParams& params);

/// @brief Convenience overload returning a new image.
cv::Mat bilateralFilterDepth(const cv::Mat& depth_m, const DepthParams& params);

}  // namespace simulcap
