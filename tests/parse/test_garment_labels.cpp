// The garment-label kernels on procedural images: the part prior, the colour model's
// K-means assignment, the majority filter, and the model's refusals.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "base/Error.h"
#include "config/Config.h"
#include "parse/ColorModel.h"
#include "parse/GarmentLabels.h"

namespace simulcap {
namespace {

TEST(FirmLabelOfPart, OnlyPartsNoGarmentCanChange) {
  EXPECT_EQ(firmLabelOfPart(BodyPart::kTorso), kLabelUpper);
  EXPECT_EQ(firmLabelOfPart(BodyPart::kLeftThigh), kLabelLower);
  EXPECT_EQ(firmLabelOfPart(BodyPart::kRightThigh), kLabelLower);
  for (BodyPart p : {BodyPart::kHead, BodyPart::kNeck, BodyPart::kLeftHand, BodyPart::kRightHand,
                     BodyPart::kLeftFoot, BodyPart::kRightFoot}) {
    EXPECT_EQ(firmLabelOfPart(p), kLabelSkin) << kBodyPartNames[static_cast<int>(p)];
  }
  for (BodyPart p : {BodyPart::kPelvis, BodyPart::kLeftShin, BodyPart::kRightShin, BodyPart::kLeftUpperArm,
                     BodyPart::kRightUpperArm, BodyPart::kLeftForearm, BodyPart::kRightForearm}) {
    EXPECT_EQ(firmLabelOfPart(p), kLabelUndecided) << kBodyPartNames[static_cast<int>(p)];
  }
}

TEST(FirmPrior, ErodesEachRegionAndLeavesTheRestToTheColours) {
  // A 40x40 torso square beside a 40x40 pelvis square, all inside the person.
  cv::Mat parts(60, 100, CV_8UC1, cv::Scalar(0));
  parts(cv::Rect(10, 10, 40, 40)).setTo(1 + static_cast<int>(BodyPart::kTorso));
  parts(cv::Rect(50, 10, 40, 40)).setTo(1 + static_cast<int>(BodyPart::kPelvis));
  const cv::Mat mask = parts > 0;
  const cv::Mat prior = firmPrior(parts, mask, 3);
  EXPECT_EQ(prior.at<uchar>(30, 30), kLabelUpper);
  EXPECT_EQ(prior.at<uchar>(30, 47), kLabelUndecided);  // within 3 px of the torso's border
  EXPECT_EQ(prior.at<uchar>(30, 70), kLabelUndecided);  // the pelvis: by colour
  EXPECT_EQ(prior.at<uchar>(5, 5), 0);                  // outside the person
  EXPECT_EQ(cv::countNonZero(prior == kLabelUpper), 34 * 34);  // 40 - 2 * 3 on each side
}

/// @brief A two-garment picture with shading and noise: left half red, right half blue,
/// a skin-coloured disc, brightness varying across the image.
cv::Mat shadedPicture(unsigned seed) {
  cv::Mat img(120, 160, CV_8UC3);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 4.0);
  for (int v = 0; v < img.rows; ++v) {
    for (int u = 0; u < img.cols; ++u) {
      const double shade = 0.55 + 0.45 * v / img.rows;
      cv::Vec3d bgr = u < 80 ? cv::Vec3d(30, 40, 200) : cv::Vec3d(170, 60, 30);
      if ((u - 40) * (u - 40) + (v - 30) * (v - 30) < 15 * 15) bgr = cv::Vec3d(140, 170, 225);
      for (int c = 0; c < 3; ++c) img.at<cv::Vec3b>(v, u)[c] = cv::saturate_cast<uchar>(shade * bgr[c] + noise(rng));
    }
  }
  return img;
}

TEST(GarmentColorModel, KMeansClustersClassifyAShadedPicture) {
  const cv::Mat img = shadedPicture(1);
  cv::Mat prior(img.size(), CV_8UC1, cv::Scalar(kLabelUndecided));
  prior(cv::Rect(60, 60, 15, 50)).setTo(kLabelUpper);   // a strip of the red half, below the disc
  prior(cv::Rect(100, 10, 40, 100)).setTo(kLabelLower);  // most of the blue half
  cv::circle(prior, cv::Point(40, 30), 10, cv::Scalar(kLabelSkin), cv::FILLED);
  const GarmentColorModel model = GarmentColorModel::fit(img, prior, ColorModelParams{}, 7);
  const cv::Mat labels = model.classify(img, cv::Mat(img.size(), CV_8UC1, cv::Scalar(255)));
  int wrong = 0;
  for (int v = 0; v < img.rows; ++v) {
    for (int u = 0; u < img.cols; ++u) {
      int truth = u < 80 ? kLabelUpper : kLabelLower;
      const int d = (u - 40) * (u - 40) + (v - 30) * (v - 30);
      if (d < 14 * 14) truth = kLabelSkin;
      if (d >= 14 * 14 && d < 16 * 16) continue;  // the disc's anti-aliased rim: either
      wrong += labels.at<uchar>(v, u) != truth;
    }
  }
  EXPECT_EQ(wrong, 0);  // shading seen only at the bottom of the red strip is still red
  // The same seed gives the same model; a round trip through colors.json keeps it.
  const GarmentColorModel again = GarmentColorModel::fromJson(model.toJson(), "colors.json");
  EXPECT_EQ(cv::countNonZero(again.classify(img, labels > 0) != labels), 0);
  EXPECT_EQ(GarmentColorModel::fit(img, prior, ColorModelParams{}, 7).toJson().dump(), model.toJson().dump());
}

TEST(GarmentColorModel, SkinInsideAGarmentRegionIsNotTheGarment) {
  // Shorts: the lower region (the thigh) is half blue cloth, half bare skin.
  const cv::Mat img = shadedPicture(2);
  img(cv::Rect(100, 60, 60, 60)).setTo(cv::Vec3b(140, 170, 225));
  cv::Mat prior(img.size(), CV_8UC1, cv::Scalar(kLabelUndecided));
  prior(cv::Rect(10, 60, 60, 50)).setTo(kLabelUpper);
  prior(cv::Rect(100, 10, 50, 100)).setTo(kLabelLower);
  cv::circle(prior, cv::Point(40, 30), 10, cv::Scalar(kLabelSkin), cv::FILLED);
  const GarmentColorModel model = GarmentColorModel::fit(img, prior, ColorModelParams{}, 3);
  EXPECT_EQ(model.labelOf(labOfBgr(cv::Vec3b(140, 170, 225))), kLabelSkin);
  EXPECT_EQ(model.labelOf(labOfBgr(cv::Vec3b(150, 55, 28))), kLabelLower);
}

TEST(GarmentColorModel, RefusesColoursTooCloseAndEmptyRegions) {
  cv::Mat img(80, 80, CV_8UC3, cv::Scalar(30, 40, 200));  // upper and lower the same red
  cv::circle(img, cv::Point(20, 20), 10, cv::Scalar(140, 170, 225), cv::FILLED);
  cv::Mat prior(img.size(), CV_8UC1, cv::Scalar(kLabelUndecided));
  prior(cv::Rect(40, 0, 40, 40)).setTo(kLabelUpper);
  prior(cv::Rect(40, 40, 40, 40)).setTo(kLabelLower);
  cv::circle(prior, cv::Point(20, 20), 8, cv::Scalar(kLabelSkin), cv::FILLED);
  try {
    GarmentColorModel::fit(img, prior, ColorModelParams{}, 1);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("too close"), std::string::npos) << what;
    EXPECT_NE(what.find("#c8281e"), std::string::npos) << what;  // the red, named
  }
  prior.setTo(kLabelUndecided, prior == kLabelSkin);
  EXPECT_THROW(GarmentColorModel::fit(img, prior, ColorModelParams{}, 1), std::runtime_error);
}

TEST(MajorityFilter, RemovesIslandsAndKeepsStraightBorders) {
  cv::Mat labels(50, 50, CV_8UC1, cv::Scalar(kLabelUpper));
  labels(cv::Rect(25, 0, 25, 50)).setTo(kLabelLower);
  labels.at<uchar>(10, 10) = kLabelSkin;                      // a one-pixel island
  labels(cv::Rect(35, 30, 2, 2)).setTo(kLabelUpper);          // a 2x2 one
  cv::Mat mask(labels.size(), CV_8UC1, cv::Scalar(255));
  mask(cv::Rect(0, 45, 50, 5)).setTo(0);
  const cv::Mat out = majorityFilter(labels, mask, 2);
  EXPECT_EQ(out.at<uchar>(10, 10), kLabelUpper);
  EXPECT_EQ(out.at<uchar>(30, 35), kLabelLower);
  for (int v = 0; v < 45; ++v) {  // the border between the halves stays where it was
    EXPECT_EQ(out.at<uchar>(v, 24), kLabelUpper);
    EXPECT_EQ(out.at<uchar>(v, 25), kLabelLower);
  }
  EXPECT_EQ(cv::countNonZero(out(cv::Rect(0, 45, 50, 5))), 0);  // outside the mask
  EXPECT_EQ(cv::countNonZero(majorityFilter(labels, mask, 0) != (labels & mask)), 0);
}

TEST(ColorModelParams, DefaultsFileMatchesTheStructDefaults) {
  Config c = Config::loadDefaults(Config::defaultDirectory() / "default.jsonc");
  const ColorModelParams p = ColorModelParams::fromConfig(c), d;
  EXPECT_EQ(p.clustersPerLabel, d.clustersPerLabel);
  EXPECT_EQ(p.maxSamples, d.maxSamples);
  EXPECT_EQ(p.outlierChi2, d.outlierChi2);
  EXPECT_EQ(p.minClusterShare, d.minClusterShare);
  EXPECT_EQ(p.covarianceFloor, d.covarianceFloor);
  EXPECT_EQ(p.minSamples, d.minSamples);
  EXPECT_EQ(p.maxConfusion, d.maxConfusion);
  EXPECT_EQ(p.skinChromaticity, d.skinChromaticity);
  c.set("parse.max_confusion=0");
  EXPECT_THROW(ColorModelParams::fromConfig(c), UsageError);
}

}  // namespace
}  // namespace simulcap
