#pragma once
/// @file FloorDetection.h
/// @brief The floor of a depth frame: RANSAC over near-horizontal planes, then least squares.
///
/// Points: every `sample_step_px`-th pixel (in u and v) with depth in [min_m, max_m].
/// Hypotheses: planes through 3 random points (a seeded generator, so the same frame gives
/// the same floor) whose upward normal lies within `max_tilt_deg` of the camera's -y and
/// which pass below the camera; the back wall (a big plane too, facing the camera) and the
/// body's front never qualify. The hypothesis with most points within `inlier_m` wins; it
/// is refined `refine_iterations` times by the least-squares plane (the smallest principal
/// axis of the inliers' covariance) of the points within `refine_inlier_m`, on all pixels.
/// Hand-written: CGAL's Efficient RANSAC finds every shape of a cloud and needs normals;
/// one constrained plane is a 3-point loop.

#include <opencv2/core/mat.hpp>
#include <string>

#include "camera/PinholeCamera.h"
#include "scene/WorldFrame.h"

namespace simulcap {

class Config;

/// @brief The "floor" config section (and the depth range of the "depth" section).
struct FloorParams {
  float minDepthM = 0.3f;       ///< depth.min_m
  float maxDepthM = 4.0f;       ///< depth.max_m
  double maxTiltDeg = 30.0;     ///< normal within this of the camera's -y (issue 12)
  int sampleStepPx = 2;         ///< RANSAC samples every this many pixels in u and v
  int iterations = 400;         ///< RANSAC hypotheses
  double inlierM = 0.03;        ///< RANSAC inlier distance
  double refineInlierM = 0.02;  ///< least-squares refinement's inlier distance
  int refineIterations = 3;
  int minInliers = 2000;        ///< fewer refined inliers: no floor in the frame
  unsigned seed = 1;

  static FloorParams fromConfig(const Config& config);
  /// @brief Empty when usable, else the problem naming the config key.
  std::string validate() const;
};

/// @brief The floor found in one frame, with the fit's figures.
struct FloorFit {
  FloorPlane plane;  ///< main-camera coordinates, normal up
  int inliers = 0;   ///< pixels within refineInlierM of the final plane
  double rmsM = 0.0; ///< their RMS distance
};

/// @brief The floor of @p depthM (CV_32FC1 metres, 0 = no measurement). Throws
/// std::runtime_error when no plane has minInliers points (saying how many the best had),
/// std::invalid_argument on a wrong image type or size.
FloorFit detectFloor(const cv::Mat& depthM, const PinholeCamera& camera, const FloorParams& params);

}  // namespace simulcap
