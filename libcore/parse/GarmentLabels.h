#pragma once
/// @file GarmentLabels.h
/// @brief The garment labels of a frame (paper Sec. 3: the human parser's output that the
/// colour model takes over) and the body-part prior of the first frame.
///
/// Labels are the palette of the sequences' gt/labels: 0 background, 1 upper cloth,
/// 2 lower cloth, 3 skin. The prior maps each body part the tracker's first-frame fit shows
/// at a pixel to a label only where no garment can differ (torso -> upper, thighs -> lower,
/// head, neck, hands, feet -> skin); the pelvis, shins, upper arms and forearms are left to
/// the colour model (a T-shirt's hem falls below the pelvis part's top, sleeves end mid
/// upper arm or at the wrist, shorts leave the shins bare).

#include <cstdint>
#include <opencv2/core/mat.hpp>

#include <Eigen/Core>

#include "base/Json.h"
#include "body/BodyModel.h"
#include "body/Skeleton.h"
#include "camera/PinholeCamera.h"
#include "io/RgbdSequence.h"

namespace simulcap {

// The label values are io/RgbdSequence.h's GtLabel (kLabelBackground .. kLabelSkin).
inline constexpr int kGarmentLabelCount = 4;         ///< background included
inline constexpr std::uint8_t kLabelUndecided = 255;  ///< a prior pixel left to the colours
extern const char* const kGarmentLabelNames[kGarmentLabelCount];  ///< "background", "upper", ...

/// @brief The firm label of body part @p part, or kLabelUndecided.
std::uint8_t firmLabelOfPart(BodyPart part);

/// @brief The part image of @p model at @p shape and @p pose seen by @p camera through
/// @p worldToMain (CV_8UC1: 1 + the BodyPart of the visible face's first vertex, 0 =
/// nothing; the rasterizer's face ids, back faces culled).
cv::Mat renderPartImage(const BodyModel& model, const Eigen::VectorXd& shape, const BodyPose& pose,
                        const PinholeCamera& camera, const Eigen::Matrix4d& worldToMain);

/// @brief The prior label image (CV_8UC1: a firm label, or kLabelUndecided, or 0 outside
/// @p personMask): each part of @p partImage mapped by firmLabelOfPart, each firm region
/// eroded by @p erodePx (part borders and the silhouette: the body under the clothes is
/// placed to a few millimetres and colours mix at the borders).
cv::Mat firmPrior(const cv::Mat& partImage, const cv::Mat& personMask, int erodePx);

/// @brief A @p radius majority filter of @p labels inside @p mask (labels 1..3; every
/// mask pixel takes the label most frequent in its (2r+1)^2 window, its own on a tie;
/// outside the mask 0): removes islands of a few pixels without moving long borders.
/// Counts by box filters (OpenCV), one per label.
cv::Mat majorityFilter(const cv::Mat& labels, const cv::Mat& mask, int radius);

/// @brief A picture of @p partImage (renderPartImage): each part its own hue, 0 black.
cv::Mat colorizeParts(const cv::Mat& partImage);

/// @brief report.json's row of frame @p frame: each label's share of the person pixels of
/// @p labels and their count.
OrderedJson labelFractions(const cv::Mat& labels, int frame);

}  // namespace simulcap
