#pragma once
/// @file TestScene.h
/// @brief A procedural geometric RGBD scene with exact ground truth: three coloured spheres
/// (labelled upper cloth, lower cloth and skin) moving over a floor in front of a wall,
/// ray-cast analytically. It exercises the sequence format, the stage framework and the
/// pipeline before the synthetic human generator exists; it is not that generator.
///
/// Depth noise is the Kinect axial model of Nguyen et al. 2012,
///   sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2  [m],
/// with no measurement where the incidence angle exceeds a limit, then millimetre
/// quantisation. Each frame draws its noise from (seed, frame), so any frame can be
/// rendered alone (resumable stages) with the same result.

#include <cstdint>

#include <opencv2/core/mat.hpp>

#include "camera/PinholeCamera.h"

namespace simulcap {

struct TestSceneSpec {
  PinholeCamera camera{640, 480, 525.0, 525.0, 319.5, 239.5};
  int frames = 60;
  double fps = 30.0;
  bool noise = true;
  double maxIncidenceDeg = 75.0;  ///< no depth beyond this angle between ray and normal
};

struct TestSceneFrame {
  cv::Mat depthMm;  ///< CV_16UC1, millimetres, 0 = no measurement
  cv::Mat color;    ///< CV_8UC3, BGR
  cv::Mat labels;   ///< CV_8UC1: 0 background, 1 upper, 2 lower, 3 skin (sphere ids)
};

/// @brief Renders frame @p index of the scene; deterministic in (spec, index, seed).
TestSceneFrame renderTestSceneFrame(const TestSceneSpec& spec, int index, std::uint32_t seed);

}  // namespace simulcap
