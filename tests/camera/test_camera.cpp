// Camera kernels: projection, depth conversion, depth to point cloud, bilateral filter.
// Procedural depth images with analytic expectations.

#include "camera/DepthFilter.h"
#include "camera/DepthImage.h"
#include "camera/PinholeCamera.h"
#include "camera/PointCloud.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace simulcap {
namespace {

PinholeCamera smallCamera() {
  PinholeCamera cam;
  cam.width = 80, cam.height = 60, cam.fx = 90.0, cam.fy = 85.0, cam.cx = 39.5, cam.cy = 29.5;
  return cam;
}

/// Depth of the plane n . X = offset seen through every pixel: z = offset / (n . ray).
cv::Mat planeDepth(const PinholeCamera& cam, const Eigen::Vector3f& n, float offset) {
  cv::Mat depth(cam.height, cam.width, CV_32FC1);
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3f ray((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0f);
      depth.at<float>(v, u) = offset / n.dot(ray);
    }
  }
  return depth;
}

TEST(PinholeCamera, ProjectBackProjectRoundTrip) {
  const PinholeCamera cam = smallCamera();
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> xy(-1.0f, 1.0f), z(0.3f, 5.0f);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3f p(xy(rng), xy(rng), z(rng));
    const Eigen::Vector2f uv = cam.project(p);
    const Eigen::Vector3f q = cam.backProject(uv.x(), uv.y(), p.z());
    EXPECT_LT((q - p).norm(), 1e-6f * p.norm() + 1e-7f);
  }
  // The principal point is the optical axis; a pixel step is 1 / f in normalised units.
  EXPECT_EQ(cam.backProject(float(cam.cx), float(cam.cy), 2.0f), Eigen::Vector3f(0, 0, 2));
  EXPECT_NEAR(cam.backProject(float(cam.cx + 1), float(cam.cy), 1.0f).x(), 1.0 / cam.fx, 1e-7);
}

TEST(DepthImage, RawToMetresDropsOutOfRange) {
  cv::Mat raw = (cv::Mat_<std::uint16_t>(1, 6) << 0, 250, 1500, 3999, 4500, 65535);
  const cv::Mat m = depthToMetres(raw, 1000.0, 0.3f, 4.0f);
  ASSERT_EQ(m.type(), CV_32FC1);
  const float expected[6] = {0.0f, 0.0f, 1.5f, 3.999f, 0.0f, 0.0f};
  for (int i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(m.at<float>(0, i), expected[i]) << i;
  // TUM's scale: 5000 units per metre.
  EXPECT_FLOAT_EQ(depthToMetres(raw, 5000.0, 0.1f, 10.0f).at<float>(0, 2), 0.3f);
  EXPECT_THROW(depthToMetres(cv::Mat(2, 2, CV_8UC1), 1000.0, 0.3f, 4.0f), std::invalid_argument);
  EXPECT_THROW(depthToMetres(raw, 0.0, 0.3f, 4.0f), std::invalid_argument);
}

TEST(DepthImage, MetresToRawRoundsAndClamps) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  cv::Mat m = (cv::Mat_<float>(1, 8) << 0.0f, -1.0f, nan, 1.2344f, 1.2346f, 70.0f, inf, 0.0004f);
  const cv::Mat raw = depthFromMetres(m, 1000.0);
  ASSERT_EQ(raw.type(), CV_16UC1);
  const std::uint16_t expected[8] = {0, 0, 0, 1234, 1235, 65535, 65535, 0};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(raw.at<std::uint16_t>(0, i), expected[i]) << i;
}

TEST(DepthImage, RawRoundTripIsExact) {
  cv::Mat raw(1, 3701, CV_16UC1);
  for (int i = 0; i < raw.cols; ++i)
    raw.at<std::uint16_t>(0, i) = static_cast<std::uint16_t>(300 + i);
  for (double scale : {1000.0, 5000.0}) {
    const cv::Mat back = depthFromMetres(depthToMetres(raw, scale, 0.0f, 100.0f), scale);
    EXPECT_EQ(cv::countNonZero(back != raw), 0) << scale;
  }
}

TEST(PointCloud, PlaneNormalsAndPoints) {
  const PinholeCamera cam = smallCamera();
  const Eigen::Vector3f n = Eigen::Vector3f(0.3f, -0.2f, -1.0f).normalized();  // faces the camera
  const float offset = n.dot(Eigen::Vector3f(0.1f, 0.0f, 1.5f));
  const cv::Mat depth = planeDepth(cam, n, offset);
  const PointCloud cloud = depthToPointCloud(depth, cam, DepthParams{});
  ASSERT_EQ(cloud.size(), std::size_t(cam.width * cam.height));  // one-sided at the border
  for (std::size_t k = 0; k < cloud.size(); ++k) {
    const int u = cloud.pixels[k] % cam.width, v = cloud.pixels[k] / cam.width;
    EXPECT_EQ(cloud.points[k], cam.backProject(float(u), float(v), depth.at<float>(v, u)));
    EXPECT_NEAR(n.dot(cloud.points[k]), offset, 1e-5f);
    EXPECT_GT(cloud.normals[k].dot(n), 1.0f - 1e-5f) << "pixel " << u << "," << v;
  }
}

TEST(PointCloud, NoNormalAcrossDepthJumpsAndHoles) {
  const PinholeCamera cam = smallCamera();
  // Left half a fronto-parallel plane at 1 m, right half at 1.5 m (a 0.5 m step).
  cv::Mat depth(cam.height, cam.width, CV_32FC1, cv::Scalar(1.0f));
  depth(cv::Rect(cam.width / 2, 0, cam.width / 2, cam.height)).setTo(1.5f);
  depth.at<float>(10, 10) = 0.0f;                    // a hole
  depth(cv::Rect(0, 30, cam.width, 1)).setTo(0.0f);  // a missing row...
  depth.at<float>(30, 5) = 1.0f;                     // ...with one lonely pixel
  DepthParams params;
  params.normal_max_depth_jump_m = 0.05f;
  const PointCloud cloud = depthToPointCloud(depth, cam, params);
  bool lonely_kept = false;
  for (std::size_t k = 0; k < cloud.size(); ++k) {
    // Every normal is the planes' normal: none mixes the two depths or the hole.
    EXPECT_GT(cloud.normals[k].dot(Eigen::Vector3f(0, 0, -1)), 1.0f - 1e-6f) << cloud.pixels[k];
    lonely_kept |= cloud.pixels[k] == 30 * cam.width + 5;
  }
  // Dropped: the hole, the missing row, and the lonely pixel (no neighbour in v).
  EXPECT_FALSE(lonely_kept);
  EXPECT_EQ(cloud.size(), std::size_t(cam.width * (cam.height - 1) - 1));
}

TEST(PointCloud, NormalsFaceTheCameraAndThreadCountDoesNotMatter) {
  const PinholeCamera cam = smallCamera();
  const Eigen::Vector3f n = Eigen::Vector3f(-0.5f, 0.4f, -1.0f).normalized();
  const cv::Mat depth = planeDepth(cam, n, n.dot(Eigen::Vector3f(0, 0, 2)));
  PointCloud one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    depthToPointCloud(depth, cam, DepthParams{}, one);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    depthToPointCloud(depth, cam, DepthParams{}, two);
  }
  ASSERT_EQ(one.size(), two.size());
  for (std::size_t k = 0; k < one.size(); ++k) {
    EXPECT_LT(one.normals[k].dot(one.points[k]), 0.0f);
    EXPECT_EQ(one.normals[k], two.normals[k]);
    EXPECT_EQ(one.pixels[k], two.pixels[k]);
  }
}

TEST(BilateralFilter, KeepsStepEdgeAndHoles) {
  const PinholeCamera cam = smallCamera();
  cv::Mat depth(cam.height, cam.width, CV_32FC1, cv::Scalar(1.0f));
  depth(cv::Rect(cam.width / 2, 0, cam.width / 2, cam.height)).setTo(1.3f);  // 0.3 m step
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> pick(0, cam.width * cam.height - 1);
  for (int i = 0; i < 300; ++i) depth.at<float>(pick(rng)) = 0.0f;  // missing pixels
  const cv::Mat out = bilateralFilterDepth(depth, DepthParams{});
  for (int i = 0; i < depth.rows * depth.cols; ++i) {
    const float d = depth.at<float>(i);
    if (d == 0) {
      EXPECT_EQ(out.at<float>(i), 0.0f) << "invalid pixel " << i << " must stay invalid";
    } else {
      EXPECT_NEAR(out.at<float>(i), d, 1e-6f) << "pixel " << i;  // no smear, no hole leak
    }
  }
}

TEST(BilateralFilter, ReducesNoiseOnTiltedPlane) {
  PinholeCamera cam = smallCamera();
  const Eigen::Vector3f n = Eigen::Vector3f(0.2f, 0.1f, -1.0f).normalized();
  const cv::Mat clean = planeDepth(cam, n, n.dot(Eigen::Vector3f(0, 0, 1.5f)));
  cv::Mat noisy = clean.clone();
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0f, 0.004f);  // 4 mm: well inside 3 sigma_m
  for (int i = 0; i < noisy.rows * noisy.cols; ++i) noisy.at<float>(i) += noise(rng);
  const cv::Mat out = bilateralFilterDepth(noisy, DepthParams{});
  // Compare away from the border (a truncated window is still unbiased on a plane to
  // first order, but keep the statistic clean).
  const int b = DepthParams{}.bilateral_radius_px;
  const cv::Rect inner(b, b, cam.width - 2 * b, cam.height - 2 * b);
  const double before = cv::norm(noisy(inner), clean(inner), cv::NORM_L2);
  const double after = cv::norm(out(inner), clean(inner), cv::NORM_L2);
  // A 7x7 Gaussian window of sigma 2 px averages ~20 effective samples: noise / ~4.
  EXPECT_LT(after, 0.4 * before) << before << " -> " << after;
  EXPECT_NEAR(cv::mean(out(inner) - clean(inner))[0], 0.0, 2e-4);  // no bias
}

TEST(BilateralFilter, InPlaceAndThreadCountGiveTheSameResult) {
  const PinholeCamera cam = smallCamera();
  cv::Mat depth(cam.height, cam.width, CV_32FC1);
  cv::RNG rng(11);
  rng.fill(depth, cv::RNG::UNIFORM, 0.95, 1.05);
  cv::Mat one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    bilateralFilterDepth(depth, one, DepthParams{});
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    bilateralFilterDepth(depth, two, DepthParams{});
  }
  EXPECT_EQ(cv::countNonZero(one != two), 0);
  cv::Mat in_place = depth.clone();
  bilateralFilterDepth(in_place, in_place, DepthParams{});
  EXPECT_EQ(cv::countNonZero(one != in_place), 0);
}

TEST(NormalMap, APlaneFacingTheCameraHasItsNormalEverywhereAndZeroOffIt) {
  const PinholeCamera cam{64, 48, 50.0, 50.0, 31.5, 23.5};
  cv::Mat depth(48, 64, CV_32FC1, cv::Scalar(2.0f));
  depth(cv::Rect(0, 0, 10, 48)).setTo(0.0f);  // no measurement on the left
  const cv::Mat n = normalMap(depth, cam, DepthParams{});
  ASSERT_EQ(n.type(), CV_32FC3);
  const cv::Vec3f c = n.at<cv::Vec3f>(20, 30);
  EXPECT_NEAR(c[0], 0.0f, 1e-6f);
  EXPECT_NEAR(c[1], 0.0f, 1e-6f);
  EXPECT_NEAR(c[2], -1.0f, 1e-6f);  // towards the camera
  EXPECT_EQ(n.at<cv::Vec3f>(20, 5), cv::Vec3f(0, 0, 0));
}

}  // namespace
}  // namespace simulcap
