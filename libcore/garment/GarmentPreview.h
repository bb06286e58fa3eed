#pragma once
/// @file GarmentPreview.h
/// @brief A picture of the garment types on a body, for a person to look at
/// (`simulcap-body gallery` writes it as garments.png). Rendering only.

#include <opencv2/core/mat.hpp>

#include "body/BodyModel.h"

namespace simulcap {

/// @brief Turntables (4 views, one row each) of the mean body in its rest T-pose wearing
/// T-shirt + trousers, long sleeve + skirt, and long sleeve + shorts, made by makeGarment
/// at its default options (upper garment blue, lower green, body skin-coloured).
cv::Mat garmentSetsPicture(const BodyModel& body);

}  // namespace simulcap
