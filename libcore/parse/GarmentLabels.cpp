#include "parse/GarmentLabels.h"

#include <array>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "body/BodyMesh.h"
#include "render/Rasterizer.h"

namespace simulcap {

const char* const kGarmentLabelNames[kGarmentLabelCount] = {"background", "upper", "lower", "skin"};

std::uint8_t firmLabelOfPart(BodyPart part) {
  switch (part) {
    case BodyPart::kTorso: return kLabelUpper;
    case BodyPart::kLeftThigh: case BodyPart::kRightThigh: return kLabelLower;
    case BodyPart::kHead: case BodyPart::kNeck: case BodyPart::kLeftHand: case BodyPart::kRightHand:
    case BodyPart::kLeftFoot: case BodyPart::kRightFoot: return kLabelSkin;
    default: return kLabelUndecided;
  }
}

cv::Mat renderPartImage(const BodyModel& model, const Eigen::VectorXd& shape, const BodyPose& pose,
                        const PinholeCamera& camera, const Eigen::Matrix4d& worldToMain) {
  const TriMesh mesh = transformMesh(posedBodyMesh(model, pose, shape), worldToMain.cast<float>());
  RasterOptions options;
  options.cull_back_faces = true;
  Rasterizer raster(camera, options);
  const RasterBuffers& b = raster.render(mesh);
  cv::Mat parts(camera.height, camera.width, CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const int f = b.face_id[b.index(u, v)];
      if (f >= 0) parts.at<std::uint8_t>(v, u) = 1 + static_cast<std::uint8_t>(model.partLabels[mesh.faces[f][0]]);
    }
  }
  return parts;
}

cv::Mat firmPrior(const cv::Mat& partImage, const cv::Mat& personMask, int erodePx) {
  if (partImage.type() != CV_8UC1 || personMask.type() != CV_8UC1 || partImage.size() != personMask.size()) {
    throw std::invalid_argument("firmPrior: part image and person mask must be CV_8UC1 of one size");
  }
  cv::Mat prior(partImage.size(), CV_8UC1, cv::Scalar(0));
  prior.setTo(kLabelUndecided, personMask);
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * erodePx + 1, 2 * erodePx + 1));
  cv::Mat inside;
  cv::erode(personMask, inside, kernel);
  cv::Mat lut(1, 256, CV_8UC1, cv::Scalar(0)), firm;  // part image value (1 + part) -> firm label
  for (int p = 0; p < static_cast<int>(BodyPart::kCount); ++p) {
    const std::uint8_t l = firmLabelOfPart(static_cast<BodyPart>(p));
    lut.at<std::uint8_t>(0, p + 1) = l == kLabelUndecided ? 0 : l;
  }
  cv::LUT(partImage, lut, firm);
  for (std::uint8_t label : {kLabelUpper, kLabelLower, kLabelSkin}) {
    cv::Mat region = firm == label;
    if (erodePx > 0) cv::erode(region, region, kernel);
    prior.setTo(label, region & inside);
  }
  return prior;
}

cv::Mat majorityFilter(const cv::Mat& labels, const cv::Mat& mask, int radius) {
  if (labels.type() != CV_8UC1 || mask.type() != CV_8UC1 || labels.size() != mask.size()) {
    throw std::invalid_argument("majorityFilter: labels and mask must be CV_8UC1 of one size");
  }
  cv::Mat out(labels.size(), CV_8UC1, cv::Scalar(0));
  if (radius <= 0) {
    labels.copyTo(out, mask);
    return out;
  }
  std::array<cv::Mat, kGarmentLabelCount> counts;
  for (int l = 1; l < kGarmentLabelCount; ++l) {
    cv::Mat indicator;
    cv::compare(labels, l, indicator, cv::CMP_EQ);
    indicator.convertTo(indicator, CV_16U, 1.0 / 255.0);
    cv::boxFilter(indicator, counts[l], CV_16U, cv::Size(2 * radius + 1, 2 * radius + 1), cv::Point(-1, -1),
                  false, cv::BORDER_CONSTANT);
  }
  for (int v = 0; v < labels.rows; ++v) {
    for (int u = 0; u < labels.cols; ++u) {
      if (!mask.at<std::uint8_t>(v, u)) continue;
      const int own = labels.at<std::uint8_t>(v, u);
      int best = own >= 1 && own < kGarmentLabelCount ? own : 0;
      int bestCount = best ? counts[best].at<std::uint16_t>(v, u) : -1;
      for (int l = 1; l < kGarmentLabelCount; ++l) {
        const int c = counts[l].at<std::uint16_t>(v, u);
        if (c > bestCount) best = l, bestCount = c;
      }
      out.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(best);
    }
  }
  return out;
}

cv::Mat colorizeParts(const cv::Mat& partImage) {
  cv::Mat lut(1, 256, CV_8UC3, cv::Scalar(0, 0, 0));
  const int parts = static_cast<int>(BodyPart::kCount);
  for (int p = 0; p < parts; ++p) {  // hues spread so that neighbouring parts differ
    const int hue = (p * 7 % parts) * 180 / parts;
    cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 200, 230)), bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    lut.at<cv::Vec3b>(0, p + 1) = bgr.at<cv::Vec3b>(0, 0);
  }
  cv::Mat parts3, out;
  cv::cvtColor(partImage, parts3, cv::COLOR_GRAY2BGR);
  cv::LUT(parts3, lut, out);
  return out;
}

OrderedJson labelFractions(const cv::Mat& labels, int frame) {
  OrderedJson row;
  row["frame"] = frame;
  const double person = cv::countNonZero(labels);
  for (int l = 1; l < kGarmentLabelCount; ++l) {
    row[kGarmentLabelNames[l]] = person > 0 ? cv::countNonZero(labels == l) / person : 0.0;
  }
  row["person_pixels"] = static_cast<int>(person);
  return row;
}

}  // namespace simulcap
