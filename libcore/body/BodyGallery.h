#pragma once
/// @file BodyGallery.h
/// @brief Pictures of a body model for a person to look at (`simulcap-body gallery`): the
/// mean shape in the T-pose, A-pose and a walking pose, its body parts, every shape
/// coefficient at -2 and +2 sd, the skinning weights of ten joints, and close-ups of the
/// places that are hard to get right (head, hand, crotch, shoulder, feet, chest, hips).
/// Rendering only: nothing here is used by the capture.

#include <functional>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include "body/BodyModel.h"
#include "body/Skeleton.h"

namespace simulcap {

/// @brief A walking pose (left leg forward, right knee bent, arms swinging, spine and neck
/// turned a little): the pose of the `*_walk` pictures.
BodyPose galleryWalkPose();

/// @brief The names of the pictures bodyGallery draws, in order (without ".png"):
/// mean_tpose, mean_parts, mean_apose, mean_walk, <coefficient>_plus2 / _minus2 for each
/// of the model's shape coefficients (the default body's names, else shape<k>),
/// weights_<joint> for ten joints, closeup_<place> for nine close-ups.
std::vector<std::string> bodyGalleryNames(const BodyModel& model);

/// @brief Draws every picture of bodyGalleryNames (four views each, 480 x 480 per view,
/// cropped to the content) and hands each to @p sink as it is made (BGR, CV_8UC3).
void bodyGallery(const BodyModel& model,
                 const std::function<void(const std::string& name, const cv::Mat& image)>& sink);

}  // namespace simulcap
