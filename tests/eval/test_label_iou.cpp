// Per-label IoU: identical images, disjoint labels, overlapping rectangles with exact
// fractions (background in or out), no labels at all, ROIs, bad input.

#include "eval/LabelIoU.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <stdexcept>

namespace simulcap {
namespace {

cv::Mat labels(int w, int h) { return cv::Mat(h, w, CV_8UC1, cv::Scalar(0)); }

TEST(LabelIoU, IdenticalImagesScoreOne) {
  cv::Mat a = labels(64, 48);
  a(cv::Rect(5, 5, 20, 10)).setTo(1);
  a(cv::Rect(30, 20, 10, 25)).setTo(2);
  a(cv::Rect(0, 40, 64, 8)).setTo(7);
  const LabelIoUResult r = labelIoU(a, a.clone());
  ASSERT_EQ(r.labels.size(), 3u);
  EXPECT_EQ(r.labels[0].label, 1);
  EXPECT_EQ(r.labels[1].label, 2);
  EXPECT_EQ(r.labels[2].label, 7);
  for (const LabelIoU& l : r.labels) EXPECT_EQ(l.iou, 1.0);
  EXPECT_EQ(r.labels[0].intersection, 200);
  EXPECT_EQ(r.labels[0].union_count, 200);
  EXPECT_EQ(r.mean_iou, 1.0);
}

TEST(LabelIoU, DisjointLabelsScoreZero) {
  cv::Mat a = labels(40, 40), b = labels(40, 40);
  a(cv::Rect(0, 0, 10, 10)).setTo(1);
  b(cv::Rect(20, 20, 10, 10)).setTo(1);  // same label, elsewhere
  b(cv::Rect(0, 0, 10, 10)).setTo(2);    // another label where A has 1
  const LabelIoUResult r = labelIoU(a, b);
  ASSERT_EQ(r.labels.size(), 2u);
  EXPECT_EQ(r.iouOf(1), 0.0);
  EXPECT_EQ(r.labels[0].union_count, 200);
  EXPECT_EQ(r.iouOf(2), 0.0);
  EXPECT_EQ(r.mean_iou, 0.0);
  EXPECT_TRUE(std::isnan(r.iouOf(3)));
}

TEST(LabelIoU, OverlappingRectanglesGiveTheExactFraction) {
  // 800-pixel rectangles overlapping in 20 x 10 = 200: IoU = 200 / 1400 = 1/7.
  cv::Mat a = labels(100, 60), b = labels(100, 60);
  a(cv::Rect(10, 10, 40, 20)).setTo(1);
  b(cv::Rect(30, 20, 40, 20)).setTo(1);
  // Label 3: A's 10 x 10 inside B's 20 x 10: 100 / 200.
  a(cv::Rect(80, 40, 10, 10)).setTo(3);
  b(cv::Rect(75, 40, 20, 10)).setTo(3);
  const LabelIoUResult r = labelIoU(a, b);
  ASSERT_EQ(r.labels.size(), 2u);
  EXPECT_EQ(r.labels[0].intersection, 200);
  EXPECT_EQ(r.labels[0].union_count, 1400);
  EXPECT_DOUBLE_EQ(r.iouOf(1), 1.0 / 7.0);
  EXPECT_DOUBLE_EQ(r.iouOf(3), 0.5);
  EXPECT_DOUBLE_EQ(r.mean_iou, (1.0 / 7.0 + 0.5) / 2);

  // With the background: 6000 pixels; A's background 6000 - 900, B's 6000 - 1000, both
  // background outside the union of the foregrounds (1400 + 200 = 1600): 4400 / 5700.
  const LabelIoUResult all = labelIoU(a, b, true);
  ASSERT_EQ(all.labels.size(), 3u);
  EXPECT_EQ(all.labels[0].label, 0);
  EXPECT_EQ(all.labels[0].intersection, 4400);
  EXPECT_EQ(all.labels[0].union_count, 5700);
  EXPECT_DOUBLE_EQ(all.iouOf(0), 4400.0 / 5700.0);
  EXPECT_DOUBLE_EQ(all.mean_iou, (4400.0 / 5700.0 + 1.0 / 7.0 + 0.5) / 3);
}

TEST(LabelIoU, NoLabelsGivesNaNMean) {
  const cv::Mat a = labels(8, 8);
  const LabelIoUResult r = labelIoU(a, a);
  EXPECT_TRUE(r.labels.empty());
  EXPECT_TRUE(std::isnan(r.mean_iou));
  EXPECT_EQ(labelIoU(a, a, true).mean_iou, 1.0);
}

TEST(LabelIoU, RegionsOfInterestAreRead) {
  // A non-continuous ROI gives the same answer as its continuous copy.
  cv::Mat big_a = labels(50, 50), big_b = labels(50, 50);
  big_a(cv::Rect(12, 12, 10, 10)).setTo(4);
  big_b(cv::Rect(17, 12, 10, 10)).setTo(4);
  const cv::Rect roi(10, 10, 20, 20);
  const cv::Mat a = big_a(roi), b = big_b(roi);
  ASSERT_FALSE(a.isContinuous());
  const LabelIoUResult r = labelIoU(a, b), c = labelIoU(a.clone(), b.clone());
  ASSERT_EQ(r.labels.size(), 1u);
  EXPECT_DOUBLE_EQ(r.iouOf(4), 50.0 / 150.0);
  EXPECT_EQ(r.labels[0].union_count, c.labels[0].union_count);
}

TEST(LabelIoU, BadInputThrows) {
  const cv::Mat a = labels(10, 10);
  EXPECT_THROW(labelIoU(a, labels(10, 11)), std::invalid_argument);
  EXPECT_THROW(labelIoU(a, cv::Mat()), std::invalid_argument);
  EXPECT_THROW(labelIoU(a, cv::Mat(10, 10, CV_16UC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(labelIoU(cv::Mat(10, 10, CV_8UC3, cv::Scalar(0)), a), std::invalid_argument);
}

}  // namespace
}  // namespace simulcap
