#pragma once
/// @file FirstFrame.h
/// @brief The world frame a capture stage finds on its first frame: the floor by RANSAC
/// (FloorDetection.h), the person above it (PersonMask.h), the origin on the floor under
/// the person's centroid, +z towards the camera (WorldFrame.h). Shared by track-body and
/// parse, so every stage of a run that finds its own floor finds the same one.

#include <filesystem>
#include <opencv2/core/mat.hpp>

#include "camera/PinholeCamera.h"
#include "scene/FloorDetection.h"
#include "scene/PersonMask.h"
#include "scene/WorldFrame.h"

namespace simulcap {

/// @brief The world frame of depth frame @p frame (@p depthM, metres). InputError naming
/// @p depthFile when no floor or no person is found.
WorldFrame findWorldFrame(const cv::Mat& depthM, const PinholeCamera& camera, const FloorParams& floorParams,
                          const PersonMaskParams& maskParams, int frame, const std::filesystem::path& depthFile);

}  // namespace simulcap
