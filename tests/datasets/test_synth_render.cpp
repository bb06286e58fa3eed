// Synthetic RGBD renderer: analytic depth and silhouette of a sphere, labels and ids, normals,
// Lambertian shading, the printed pattern, double-sided garments (the inside of a sleeve),
// the environment from the main and back cameras, camera poses, the sensor frame and
// determinism.

#include "synth/SynthRender.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>

namespace simulcap {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// 640 x 480 Kinect-like intrinsics with the principal point on a pixel centre.
PinholeCamera onAxisCamera() { return PinholeCamera{640, 480, 525.0, 525.0, 320.0, 240.0}; }
/// The sequences' default camera.
PinholeCamera kinectCamera() { return PinholeCamera{640, 480, 525.0, 525.0, 319.5, 239.5}; }

SynthSurface surface(const TriMesh& mesh, std::uint8_t label, const Vec3f& albedo, bool cull) {
  SynthSurface s;
  s.mesh = &mesh;
  s.label = label;
  s.albedo = albedo;
  s.backFaceCulling = cull;
  return s;
}

/// A square at z = @p z facing the camera at the origin (normal -z), side 2 * @p half.
TriMesh facingQuad(float z, float half) {
  return makeRectangle(Vec3f(0, 0, z), Vec3f::UnitY(), Vec3f::UnitX(), half, half,
                       1);  // y x x = -z
}

/// An open tube around the z axis, z in [z0, z1], outward-facing (no caps).
TriMesh openCylinder(float radius, float z0, float z1, int segments, int stacks) {
  TriMesh m;
  for (int j = 0; j <= stacks; ++j) {
    const float z = z0 + (z1 - z0) * float(j) / float(stacks);
    for (int k = 0; k < segments; ++k) {
      const double phi = 2 * kPi * k / segments;
      m.vertices.emplace_back(float(radius * std::cos(phi)), float(radius * std::sin(phi)), z);
    }
  }
  auto id = [&](int k, int j) { return j * segments + (k % segments); };
  for (int j = 0; j < stacks; ++j) {
    for (int k = 0; k < segments; ++k) {
      m.faces.emplace_back(id(k, j), id(k + 1, j), id(k + 1, j + 1));
      m.faces.emplace_back(id(k, j), id(k + 1, j + 1), id(k, j + 1));
    }
  }
  return m;
}

bool sameMat(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

Vec3f linearRgb(const cv::Vec3b& bgr) {
  return {srgbToLinear(bgr[2] / 255.0f), srgbToLinear(bgr[1] / 255.0f),
          srgbToLinear(bgr[0] / 255.0f)};
}

/// World point seen at pixel (u, v) of @p view.
Vec3f worldPoint(const SynthView& view, const PinholeCamera& cam, const SynthCameraPose& pose,
                 int u, int v) {
  const Vec3f pc = cam.backProject(float(u), float(v), view.depthM.at<float>(v, u));
  return (pose.cameraToWorld() * pc.homogeneous()).head<3>();
}

TEST(SynthRender, SphereDepthSilhouetteLabelsAndNormals) {
  const PinholeCamera cam = onAxisCamera();
  const float r = 0.3f, d = 2.0f;
  const TriMesh sphere = makeUvSphere(Vec3f(0, 0, d), r, 64, 128);
  const TriMesh wall = facingQuad(3.5f, 3.0f);
  const std::vector<SynthSurface> scene = {surface(sphere, 1, Vec3f(0.8f, 0.1f, 0.1f), true),
                                           surface(wall, 0, Vec3f(0.6f, 0.6f, 0.6f), true)};
  const SynthView view = renderSynthView(cam, Eigen::Matrix4f::Identity(), scene);

  // Depth at the centre pixel: the near pole, d - r.
  const float zc = view.depthM.at<float>(240, 320);
  std::printf("centre depth %.6f m (analytic %.6f)\n", zc, d - r);
  EXPECT_NEAR(zc, d - r, 2e-4f);

  // Silhouette: a circle of radius f r / sqrt(d^2 - r^2) pixels.
  const double expectedRadius = cam.fx * r / std::sqrt(double(d) * d - double(r) * r);
  const int count = cv::countNonZero(view.labels == 1);
  const double areaRadius = std::sqrt(count / kPi);
  int left = 640, right = -1;
  for (int u = 0; u < 640; ++u) {
    if (view.labels.at<std::uint8_t>(240, u) == 1)
      left = std::min(left, u), right = std::max(right, u);
  }
  const double rowRadius = 0.5 * (right - left + 1);
  std::printf("silhouette radius: area %.3f px, centre row %.1f px, analytic %.3f px\n", areaRadius,
              rowRadius, expectedRadius);
  EXPECT_NEAR(areaRadius, expectedRadius, 0.3);
  EXPECT_NEAR(rowRadius, expectedRadius, 1.0);

  // Labels and ids: sphere 1 / id 0 in the middle, wall 0 / id 1 around it.
  EXPECT_EQ(view.labels.at<std::uint8_t>(240, 320), 1);
  EXPECT_EQ(view.ids.at<std::int32_t>(240, 320), 0);
  EXPECT_EQ(view.labels.at<std::uint8_t>(10, 10), 0);
  EXPECT_EQ(view.ids.at<std::int32_t>(10, 10), 1);
  EXPECT_NEAR(view.depthM.at<float>(10, 10), 3.5f, 1e-4f);
  EXPECT_GE(view.faces.at<std::int32_t>(240, 320), 0);

  // Normals: the centre faces the camera, the right rim points right (+x).
  const cv::Vec3f nc = view.normals.at<cv::Vec3f>(240, 320);
  std::printf("centre normal (%.5f, %.5f, %.5f)\n", nc[0], nc[1], nc[2]);
  EXPECT_LT(nc[2], -0.999f);
  const cv::Vec3f nr = view.normals.at<cv::Vec3f>(240, right);
  EXPECT_GT(nr[0], 0.9f);
  EXPECT_NEAR(cv::norm(nr), 1.0, 1e-4);

  // Colour in BGR order: the red sphere has R > B.
  const cv::Vec3b c = view.color.at<cv::Vec3b>(240, 320);
  EXPECT_GT(c[2], c[0] + 50);
}

TEST(SynthRender, LambertianShadingFollowsCosine) {
  const PinholeCamera cam = onAxisCamera();
  const float tilt = float(60.0 * kPi / 180.0);
  const TriMesh facing = makeQuad(Vec3f(-0.35f, 0, 2.0f), Vec3f(0, 0, -1), 0.4f, 1);
  const TriMesh tilted =
      makeQuad(Vec3f(0.35f, 0, 2.0f), Vec3f(std::sin(tilt), 0, -std::cos(tilt)), 0.4f, 1);
  const float albedo = 0.6f;
  std::vector<SynthSurface> scene = {surface(facing, 1, Vec3f::Constant(albedo), true),
                                     surface(tilted, 1, Vec3f::Constant(albedo), true)};
  for (SynthSurface& s : scene) s.normals = SynthNormals::kFlat;
  SynthLighting light;
  light.towardLight = Vec3f(0, 0, -1);  // from the camera
  light.intensity = 1.0f;
  light.ambient = 0.0f;
  const SynthView view = renderSynthView(cam, Eigen::Matrix4f::Identity(), scene, light);

  const Eigen::Vector2f pa = cam.project(Vec3f(-0.35f, 0, 2.0f));
  const Eigen::Vector2f pb = cam.project(Vec3f(0.35f, 0, 2.0f));
  ASSERT_EQ(view.ids.at<std::int32_t>(int(pa.y()), int(pa.x())), 0);
  ASSERT_EQ(view.ids.at<std::int32_t>(int(pb.y()), int(pb.x())), 1);
  const Vec3f la = linearRgb(view.color.at<cv::Vec3b>(int(pa.y()), int(pa.x())));
  const Vec3f lb = linearRgb(view.color.at<cv::Vec3b>(int(pb.y()), int(pb.x())));
  const float ratio = lb.x() / la.x();
  std::printf("facing %.4f (expected %.4f), tilted %.4f, ratio %.4f (cos 60 = 0.5)\n", la.x(),
              albedo, lb.x(), ratio);
  EXPECT_NEAR(la.x(), albedo, 0.005f);
  EXPECT_NEAR(ratio, std::cos(tilt), 0.01f);

  // Ambient adds a constant: facing = albedo (ambient + 1).
  light.ambient = 0.25f;
  const SynthView lit = renderSynthView(cam, Eigen::Matrix4f::Identity(), scene, light);
  EXPECT_NEAR(linearRgb(lit.color.at<cv::Vec3b>(int(pa.y()), int(pa.x()))).x(), albedo * 1.25f,
              0.005f);
}

TEST(SynthRender, PrintedPatternKeepsHue) {
  const PinholeCamera cam = onAxisCamera();
  const TriMesh quad = facingQuad(2.0f, 0.4f);
  SynthSurface s = surface(quad, 1, Vec3f(0.8f, 0.3f, 0.15f), true);
  s.patternContrast = 0.5f;
  s.patternPeriodM = 0.05f;
  s.pattern = SynthPattern::kStripes;
  s.patternAxis = Vec3f::UnitY();
  SynthLighting light;
  light.intensity = 0.0f;
  light.ambient = 1.0f;  // colour = albedo * pattern
  const SynthView view = renderSynthView(cam, Eigen::Matrix4f::Identity(), {s}, light);

  int bright = 0, dark = 0;
  double maxChromaError = 0;
  for (int v = 150; v < 330; ++v) {
    const Vec3f c = linearRgb(view.color.at<cv::Vec3b>(v, 320));
    const Vec3f chroma = c / c.sum();
    maxChromaError = std::max(maxChromaError,
                              double((chroma - s.albedo / s.albedo.sum()).cwiseAbs().maxCoeff()));
    if (std::abs(c.x() - 0.8f) < 0.01f) ++bright;
    if (std::abs(c.x() - 0.4f) < 0.01f) ++dark;
  }
  std::printf("stripes: %d bright, %d dark rows of 180, max chromaticity error %.4f\n", bright,
              dark, maxChromaError);
  EXPECT_GT(bright, 60);
  EXPECT_GT(dark, 60);
  EXPECT_EQ(bright + dark, 180);
  EXPECT_LT(maxChromaError, 0.01);

  // Pattern coordinates attached to the vertices (a print that moves with the cloth): equal
  // to the world positions they give the same image; shifted by one period (one cell) along the
  // stripe axis they swap bright and dark.
  std::vector<Vec3f> rest = quad.vertices;
  s.patternPoints = &rest;
  const SynthView same = renderSynthView(cam, Eigen::Matrix4f::Identity(), {s}, light);
  EXPECT_TRUE(sameMat(same.color, view.color));
  for (Vec3f& q : rest) q.y() += 0.05f;
  const SynthView swapped = renderSynthView(cam, Eigen::Matrix4f::Identity(), {s}, light);
  int flipped = 0;
  for (int v = 150; v < 330; ++v) {
    const float a = linearRgb(view.color.at<cv::Vec3b>(v, 320)).x();
    const float b = linearRgb(swapped.color.at<cv::Vec3b>(v, 320)).x();
    flipped += std::abs(a - b) > 0.3f;
  }
  EXPECT_GT(flipped, 150);
  std::vector<Vec3f> wrong(3);
  s.patternPoints = &wrong;
  EXPECT_THROW(renderSynthView(cam, Eigen::Matrix4f::Identity(), {s}, light),
               std::invalid_argument);
}

TEST(SynthRender, QuadSeenFromBehindNeedsDoubleSided) {
  const PinholeCamera cam = onAxisCamera();
  // Normal +z: the camera at the origin sees its back.
  const TriMesh quad = makeRectangle(Vec3f(0, 0, 2), Vec3f::UnitX(), Vec3f::UnitY(), 0.3f, 0.3f, 2);
  const SynthView culled = renderSynthView(cam, Eigen::Matrix4f::Identity(),
                                           {surface(quad, 1, Vec3f::Constant(0.5f), true)});
  EXPECT_EQ(cv::countNonZero(culled.depthM), 0);
  EXPECT_EQ(culled.ids.at<std::int32_t>(240, 320), -1);

  const SynthView both = renderSynthView(cam, Eigen::Matrix4f::Identity(),
                                         {surface(quad, 1, Vec3f::Constant(0.5f), false)});
  EXPECT_NEAR(both.depthM.at<float>(240, 320), 2.0f, 1e-5f);
  EXPECT_EQ(both.labels.at<std::uint8_t>(240, 320), 1);
  // The normal is flipped to the seen side.
  EXPECT_LT(both.normals.at<cv::Vec3f>(240, 320)[2], -0.999f);
}

TEST(SynthRender, InsideOfASleeveIsDrawnWhenDoubleSided) {
  const PinholeCamera cam = onAxisCamera();
  // Looking down an open tube of radius 0.1 m from z = 1.5 to 2.0 m: the front rim projects to
  // 35 px, the back rim to 26.25 px; a pixel 30 px off-centre sees the inner wall at
  // z = 0.1 * 525 / 30 = 1.75 m.
  const TriMesh sleeve = openCylinder(0.1f, 1.5f, 2.0f, 128, 8);
  const SynthView culled = renderSynthView(cam, Eigen::Matrix4f::Identity(),
                                           {surface(sleeve, 1, Vec3f(0.2f, 0.3f, 0.8f), true)});
  EXPECT_EQ(culled.depthM.at<float>(240, 350), 0.0f);

  const SynthView open = renderSynthView(cam, Eigen::Matrix4f::Identity(),
                                         {surface(sleeve, 1, Vec3f(0.2f, 0.3f, 0.8f), false)});
  const float z = open.depthM.at<float>(240, 350);
  const cv::Vec3f n = open.normals.at<cv::Vec3f>(240, 350);
  std::printf("inner wall at 30 px: depth %.4f m (analytic 1.75), normal (%.3f, %.3f, %.3f)\n", z,
              n[0], n[1], n[2]);
  EXPECT_NEAR(z, 1.75f, 0.002f);
  EXPECT_LT(n[0], -0.99f);                           // the inside faces the axis
  EXPECT_EQ(open.depthM.at<float>(240, 320), 0.0f);  // through the tube: nothing behind
  // 20 px off-centre is inside the back rim (26 px): nothing either.
  EXPECT_EQ(open.depthM.at<float>(240, 340), 0.0f);
}

TEST(SynthRender, EnvironmentFromTheMainCamera) {
  const PinholeCamera cam = kinectCamera();
  const SynthCameraPose pose = mainCameraPose(2.3f, 1.0f, 0.9f);
  EXPECT_TRUE(pose.centre().isApprox(Vec3f(0, 1.0f, 2.3f), 1e-6f));
  const SynthEnvironmentMeshes env = makeEnvironment();
  const std::vector<SynthSurface> scene = env.surfaces();
  ASSERT_EQ(scene.size(), 3u);  // floor, wall, rear wall
  const SynthView view = renderSynthView(cam, pose, scene);

  EXPECT_EQ(cv::countNonZero(view.depthM == 0), 0) << "the environment fills the view";
  EXPECT_EQ(cv::countNonZero(view.ids == 2), 0) << "the rear wall is behind the camera";
  EXPECT_EQ(cv::countNonZero(view.labels), 0);
  // Bottom row: floor, y = 0; top row: the wall at z = -2.
  int floorPixels = 0, minGrey = 255, maxGrey = 0;
  for (int u = 0; u < cam.width; ++u) {
    ASSERT_EQ(view.ids.at<std::int32_t>(cam.height - 1, u), 0);
    EXPECT_NEAR(worldPoint(view, cam, pose, u, cam.height - 1).y(), 0.0f, 2e-3f);
    ASSERT_EQ(view.ids.at<std::int32_t>(0, u), 1);
    EXPECT_NEAR(worldPoint(view, cam, pose, u, 0).z(), -2.0f, 2e-3f);
  }
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      if (view.ids.at<std::int32_t>(v, u) != 0) continue;
      ++floorPixels;
      const int g = view.color.at<cv::Vec3b>(v, u)[1];
      minGrey = std::min(minGrey, g), maxGrey = std::max(maxGrey, g);
    }
  }
  // Which rows show the floor: the first row (from the top) whose centre pixel is floor.
  int horizon = -1;
  for (int v = 0; v < cam.height && horizon < 0; ++v) {
    if (view.ids.at<std::int32_t>(v, 320) == 0) horizon = v;
  }
  std::printf("floor: %d pixels, from row %d down, checker green %d..%d\n", floorPixels, horizon,
              minGrey, maxGrey);
  EXPECT_GT(horizon, cam.height / 2) << "the floor is in the lower part of the image";
  EXPECT_GT(maxGrey - minGrey, 20) << "the floor is checkered";
  // The floor normal is world +y.
  const cv::Vec3f n = view.normals.at<cv::Vec3f>(cam.height - 1, 320);
  const Eigen::Matrix3f camToWorld = pose.cameraToWorld().topLeftCorner<3, 3>();
  const Vec3f nw = camToWorld * Vec3f(n[0], n[1], n[2]);
  EXPECT_GT(nw.y(), 0.9999f);
}

TEST(SynthRender, BackCameraMirrorsAndSeesThroughTheWallFromBehind) {
  const PinholeCamera cam = kinectCamera();
  const SynthCameraPose main = mainCameraPose(2.3f, 1.0f, 0.9f);
  const SynthCameraPose back = backCameraPose(2.3f, 1.0f, 0.9f);
  EXPECT_TRUE(back.centre().isApprox(Vec3f(0, 1.0f, -2.3f), 1e-6f));

  auto pixel = [&](const SynthCameraPose& pose, const Vec3f& p) {
    return cam.project((pose.worldToCamera * p.homogeneous()).head<3>());
  };
  // A point in the plane z = 0 through the subject appears at mirrored x, same y.
  const Vec3f p(0.3f, 1.2f, 0.0f);
  const Eigen::Vector2f um = pixel(main, p), ub = pixel(back, p);
  std::printf("(0.3, 1.2, 0): main u %.3f v %.3f, back u %.3f v %.3f (cx %.1f)\n", um.x(), um.y(),
              ub.x(), ub.y(), cam.cx);
  EXPECT_GT(um.x(), cam.cx + 50);
  EXPECT_NEAR(ub.x() - cam.cx, -(um.x() - cam.cx), 1e-3);
  EXPECT_NEAR(ub.y(), um.y(), 1e-3);
  // In general the back camera sees (x, y, z) where the main one sees (-x, y, -z).
  const Vec3f q(-0.2f, 0.4f, 0.35f);
  EXPECT_TRUE(pixel(back, q).isApprox(pixel(main, Vec3f(-q.x(), q.y(), -q.z())), 1e-5f));
  // T_main_from_cam: its translation is the back camera's centre in main coordinates.
  const Eigen::Matrix4f t = mainFromCamera(main, back);
  const Vec3f centreInMain = (main.worldToCamera * back.centre().homogeneous()).head<3>();
  const Vec3f tt = t.topRightCorner<3, 1>();
  const Eigen::Matrix3f tr = t.topLeftCorner<3, 3>();
  EXPECT_TRUE(tt.isApprox(centreInMain, 1e-5f));
  EXPECT_NEAR(tr.determinant(), 1.0f, 1e-5f);

  // A subject at the origin is seen by both; the back camera stands behind the wall at
  // z = -2 and sees through it (single-sided), onto the rear wall at z = +3.
  const TriMesh body = makeUvSphere(Vec3f(0, 0.9f, 0), 0.25f, 32, 64);
  const SynthEnvironmentMeshes env = makeEnvironment();
  std::vector<SynthSurface> scene = env.surfaces();
  scene.push_back(surface(body, 3, Vec3f(0.8f, 0.6f, 0.5f), true));
  const SynthView mv = renderSynthView(cam, main, scene);
  const SynthView bv = renderSynthView(cam, back, scene);
  EXPECT_EQ(mv.labels.at<std::uint8_t>(240, 320), 3);
  EXPECT_EQ(bv.labels.at<std::uint8_t>(240, 320), 3);
  EXPECT_NEAR(bv.depthM.at<float>(240, 320), std::sqrt(2.3f * 2.3f + 0.01f) - 0.25f, 0.01f);
  EXPECT_EQ(bv.ids.at<std::int32_t>(0, 320), 2);
  EXPECT_NEAR(worldPoint(bv, cam, back, 320, 0).z(), 3.0f, 2e-3f);
  EXPECT_EQ(cv::countNonZero(bv.ids == 1), 0);
  // Skin pixel counts agree (the scene is symmetric).
  EXPECT_NEAR(cv::countNonZero(mv.labels == 3), cv::countNonZero(bv.labels == 3), 50);
}

TEST(SynthRender, SensorFrameOnAFlatWall) {
  const PinholeCamera cam = onAxisCamera();
  const TriMesh wall = facingQuad(2.0f, 0.5f);  // 262 px square in the middle, nothing around
  const SynthView view = renderSynthView(cam, Eigen::Matrix4f::Identity(),
                                         {surface(wall, 0, Vec3f::Constant(0.5f), true)});
  const SensorParams params;
  const SynthFrame frame = makeSensorFrame(view, cam, params, 7, 3);
  ASSERT_EQ(frame.depth.type(), CV_16UC1);
  ASSERT_EQ(frame.color.type(), CV_8UC3);
  ASSERT_EQ(frame.depth.size(), view.depthM.size());
  const cv::Mat theta = incidenceFromNormals(view.normals, cam);

  int interior = 0, within = 0, emptyNonZero = 0, emptyOutsideBandNonZero = 0;
  double sum = 0, sum2 = 0;
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const float z = view.depthM.at<float>(v, u);
      const std::uint16_t raw = frame.depth.at<std::uint16_t>(v, u);
      const bool band = frame.flags.at<std::uint8_t>(v, u) & kSensorEdgeBand;
      if (z == 0) {
        emptyNonZero += raw != 0;
        emptyOutsideBandNonZero += raw != 0 && !band;
        continue;
      }
      if (band) continue;
      ++interior;
      ASSERT_GT(raw, 0) << "at (" << u << ", " << v << ")";
      const double err = raw / params.depth_scale - z;
      const double sigma = params.axialSigma(z, theta.at<float>(v, u));
      within += std::abs(err) <= 3 * sigma + 0.5 / params.depth_scale;
      sum += err, sum2 += err * err;
    }
  }
  const double mean = sum / interior, sd = std::sqrt(sum2 / interior - mean * mean);
  const double sigma0 = params.axialSigma(2.0, 0.0);
  std::printf(
      "flat wall at 2 m: %d interior pixels, %.4f within 3 sigma, mean %.3f mm, sd %.3f "
      "mm (sigma %.3f mm); empty pixels with depth: %d (outside the edge band %d)\n",
      interior, double(within) / interior, 1e3 * mean, 1e3 * sd, 1e3 * sigma0, emptyNonZero,
      emptyOutsideBandNonZero);
  EXPECT_GT(interior, 60000);
  EXPECT_GE(double(within) / interior, 0.995);
  EXPECT_LT(std::abs(mean), 0.3e-3);
  EXPECT_NEAR(sd, sigma0, 0.05 * sigma0);
  EXPECT_EQ(emptyOutsideBandNonZero, 0);
  EXPECT_LT(emptyNonZero, 4 * 262 * 2);  // only a thin band around the square grows
}

TEST(SynthRender, Deterministic) {
  const PinholeCamera cam = kinectCamera();
  const SynthEnvironmentMeshes env = makeEnvironment();
  const TriMesh body = makeUvSphere(Vec3f(0, 0.9f, 0), 0.25f, 32, 64);
  const TriMesh sleeve = openCylinder(0.08f, -0.2f, 0.2f, 48, 4);
  std::vector<SynthSurface> scene = env.surfaces();
  scene.push_back(surface(body, 3, Vec3f(0.8f, 0.6f, 0.5f), true));
  SynthSurface cloth = surface(sleeve, 1, Vec3f(0.7f, 0.1f, 0.1f), false);
  cloth.patternContrast = 0.4f;
  cloth.pattern = SynthPattern::kChecker;
  scene.push_back(cloth);
  const SynthCameraPose pose = mainCameraPose();
  const SynthView a = renderSynthView(cam, pose, scene);
  const SynthView b = renderSynthView(cam, pose, scene);
  EXPECT_TRUE(sameMat(a.depthM, b.depthM));
  EXPECT_TRUE(sameMat(a.normals, b.normals));
  EXPECT_TRUE(sameMat(a.labels, b.labels));
  EXPECT_TRUE(sameMat(a.ids, b.ids));
  EXPECT_TRUE(sameMat(a.faces, b.faces));
  EXPECT_TRUE(sameMat(a.color, b.color));
  EXPECT_GT(cv::countNonZero(a.labels == 1), 100);

  const SensorParams params;
  const SynthFrame f1 = makeSensorFrame(a, cam, params, 42, 5);
  const SynthFrame f2 = makeSensorFrame(b, cam, params, 42, 5);
  EXPECT_TRUE(sameMat(f1.depth, f2.depth));
  EXPECT_TRUE(sameMat(f1.color, f2.color));
  EXPECT_TRUE(sameMat(f1.flags, f2.flags));
  const SynthFrame f3 = makeSensorFrame(a, cam, params, 43, 5);
  EXPECT_FALSE(sameMat(f1.depth, f3.depth));
  EXPECT_FALSE(sameMat(f1.color, f3.color));
}

TEST(SynthRender, RejectsBadInput) {
  const PinholeCamera cam = onAxisCamera();
  const TriMesh quad = facingQuad(2.0f, 0.5f);
  SynthSurface s = surface(quad, 1, Vec3f::Constant(0.5f), true);
  EXPECT_NO_THROW(renderSynthView(cam, Eigen::Matrix4f::Identity(), {s}));
  SynthSurface bad = s;
  bad.mesh = nullptr;
  EXPECT_THROW(renderSynthView(cam, Eigen::Matrix4f::Identity(), {bad}), std::invalid_argument);
  bad = s;
  bad.label = 4;
  EXPECT_THROW(renderSynthView(cam, Eigen::Matrix4f::Identity(), {bad}), std::invalid_argument);
  bad = s;
  bad.albedo = Vec3f(1.5f, 0, 0);
  EXPECT_THROW(renderSynthView(cam, Eigen::Matrix4f::Identity(), {bad}), std::invalid_argument);
  Eigen::Matrix4f scaled = Eigen::Matrix4f::Identity();
  scaled(0, 0) = 2;
  EXPECT_THROW(renderSynthView(cam, scaled, {s}), std::invalid_argument);
  EXPECT_THROW(lookAt(Vec3f(0, 1, 0), Vec3f(0, 0, 0)), std::invalid_argument);  // parallel to up
}

}  // namespace
}  // namespace simulcap
