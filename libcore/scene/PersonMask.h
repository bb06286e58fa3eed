#pragma once
/// @file PersonMask.h
/// @brief Which pixels of a depth frame are the person: the capture stages' foreground.
///
/// 1. Candidates: depth in [min_m, max_m] and more than `floor_clearance_m` above the floor.
/// 2. Components: 4-neighbours join when both are candidates and their depths differ by at
///    most `depth_jump_m`; the largest component is the person. Parts half hidden behind
///    its front (the far arm or leg while turning) are components of their own behind a
///    depth step: one of at least `min_part_px` pixels joins when it comes within
///    `attach_radius_px` of the person across a step of at most `attach_gap_m`
///    (transitively). A flying pixel at the silhouette (a depth between the person's and
///    the background's, Nguyen et al. 2012) joins only if it lies within the jump of a
///    person pixel next to it; otherwise it is a speck of its own and dropped.
/// 3. Filled in: holes enclosed by the person of at most `fill_holes_px` pixels WITHOUT a
///    measurement (grazing surfaces inside the silhouette; holes measured out of range or
///    on the floor are background seen past the person, e.g. between arm and torso), then
///    `rim_px` rings of non-floor pixels around the silhouette (the sensor measures nothing
///    on its grazing band beyond 75 degrees of incidence, and lateral noise and mixed
///    pixels move about a pixel of it to the background).

#include <opencv2/core/mat.hpp>
#include <string>

#include "camera/PinholeCamera.h"
#include "scene/WorldFrame.h"

namespace simulcap {

class Config;

/// @brief The "person" config section (and the depth range of the "depth" section).
struct PersonMaskParams {
  float minDepthM = 0.3f;         ///< depth.min_m
  float maxDepthM = 4.0f;         ///< depth.max_m
  double floorClearanceM = 0.01;  ///< points lower than this above the floor are floor
  double depthJumpM = 0.10;       ///< neighbours farther apart in depth are not connected
  double attachGapM = 0.6;        ///< a part behind the person joins across a step up to this
  int attachRadiusPx = 3;         ///< ... when it comes this close to it in the image
  int minPartPx = 20;             ///< ... and has at least this many pixels
  int minPixels = 500;            ///< a smaller largest component: no person in the frame
  int fillHolesPx = 400;          ///< largest enclosed no-measurement hole that is filled
  int rimPx = 1;                  ///< rings of non-floor pixels added around the silhouette

  static PersonMaskParams fromConfig(const Config& config);
  /// @brief Empty when usable, else the problem naming the config key.
  std::string validate() const;
};

/// @brief The mask and what went into it (for logs and previews).
struct PersonMask {
  cv::Mat mask;          ///< CV_8UC1, 255 = person
  int componentPx = 0;   ///< pixels of the largest component (before filling)
  int filledPx = 0;      ///< pixels added by the hole and rim fill
  int floorPx = 0;       ///< in-range pixels removed as floor
};

/// @brief The person in @p depthM (CV_32FC1 metres, 0 = no measurement; NOT cropped to the
/// depth range, so that out-of-range background is told from missing measurements).
/// Throws std::runtime_error when the largest component has fewer than minPixels pixels,
/// std::invalid_argument on a wrong image type or size.
PersonMask personMask(const cv::Mat& depthM, const PinholeCamera& camera, const FloorPlane& floor,
                      const PersonMaskParams& params);

/// @brief Sets to 0 the pixels of @p depthM (CV_32FC1 metres) whose point lies less than
/// @p clearanceM above @p floor (e.g. fusion keeping the floor's noise near the feet out).
void dropNearFloor(cv::Mat& depthM, const PinholeCamera& camera, const FloorPlane& floor, double clearanceM);

/// @brief The centroid of the person's depth points (main camera): @p mask's pixels with
/// depth in @p depthM; the subject point of worldFrameFromFloor until a body is fitted.
/// std::runtime_error when the mask holds no pixel with depth.
Eigen::Vector3d personCentroid(const cv::Mat& depthM, const cv::Mat& mask, const PinholeCamera& camera);

}  // namespace simulcap
