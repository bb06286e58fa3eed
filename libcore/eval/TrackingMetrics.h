#pragma once
/// @file TrackingMetrics.h
/// @brief The body tracker's figures beyond the joint errors (JointError.h):
///
///   front share = |{v : z(v) < z_clean(pixel(v)) - margin}| / |{v : pixel(v) has clean depth}|
///
/// over the posed body's vertices v in main-camera coordinates, z_clean the depth before
/// noise (gt/depth): how much of the body sits in front of the observed surface (the
/// interpenetration Eq. 2 fights; vertices behind the surface are hidden, not wrong).
/// Lost frames: MPJPE above lostMm; an unrecovered loss: more than maxRun lost in a row.

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "camera/PinholeCamera.h"

namespace simulcap {

/// @brief The front share of @p cameraVertices (3n, main camera) against @p cleanDepthM
/// (CV_32FC1 metres, 0 = none); @p projected receives the denominator.
double bodyFrontShare(const std::vector<double>& cameraVertices, const cv::Mat& cleanDepthM,
                      const PinholeCamera& camera, double marginM, int* projected = nullptr);

struct TrackLosses {
  int lostFrames = 0;      ///< frames with MPJPE > lostMm
  int longestRun = 0;      ///< most lost frames in a row
  int unrecoveredRuns = 0; ///< runs longer than maxRun
};

/// @brief Lost frames and runs of @p mpjpeMm (one per frame, in order).
TrackLosses trackLosses(const std::vector<double>& mpjpeMm, double lostMm = 100.0, int maxRun = 10);

}  // namespace simulcap
