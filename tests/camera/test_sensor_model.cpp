// Sensor model (libcore/camera/SensorModel.h): measured noise statistics on synthetic clean
// renders with analytic depth (planes, a square in front of a wall) against the formulas of
// Nguyen, Izadi, Lovell 2012; determinism; edges; colour noise; bad input.

#include "camera/SensorModel.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "base/Error.h"
#include "config/Config.h"

namespace simulcap {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

PinholeCamera makeCamera(int w, int h, double f = 525.0) {
  PinholeCamera cam;
  cam.width = w, cam.height = h, cam.fx = f, cam.fy = f;
  cam.cx = (w - 1) / 2.0, cam.cy = (h - 1) / 2.0;
  return cam;
}

/// Nguyen et al. 2012 written out with the paper's constants (independent of SensorParams).
double nguyenAxialSigma(double z, double theta) {
  const double r = theta / (kPi / 2 - theta);
  return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4) + 0.0001 / std::sqrt(z) * r * r;
}

Eigen::Vector3d rayOf(const PinholeCamera& cam, int u, int v) {
  return {(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0};
}

/// Plane through (0, 0, z0) whose normal is the camera's -z axis turned by @p tilt about the
/// vertical (y) axis: depth z = n.P0 / n.r per pixel, normals n everywhere.
SensorInput tiltedPlane(const PinholeCamera& cam, double z0, double tilt_rad) {
  const Eigen::Vector3d n(std::sin(tilt_rad), 0.0, -std::cos(tilt_rad));
  SensorInput in;
  in.depth_m.create(cam.height, cam.width, CV_32FC1);
  in.normals.create(cam.height, cam.width, CV_32FC3);
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      in.depth_m.at<float>(v, u) = static_cast<float>(z0 * n.z() / n.dot(rayOf(cam, u, v)));
      in.normals.at<cv::Vec3f>(v, u) = cv::Vec3f(float(n.x()), float(n.y()), float(n.z()));
    }
  }
  return in;
}

/// Incidence angle of pixel (u, v) for normal @p n, as the model defines it.
double incidence(const PinholeCamera& cam, int u, int v, const Eigen::Vector3d& n) {
  const Eigen::Vector3d r = rayOf(cam, u, v);
  return std::acos(std::min(1.0, std::abs(n.dot(r)) / (n.norm() * r.norm())));
}

/// A wall at z_bg (id 1) with a square at z_fg (id 2) over [x0, x1) x [y0, y1); normals face
/// the camera. z_bg = 0 leaves the background empty.
SensorInput squareScene(const PinholeCamera& cam, float z_fg, float z_bg, int x0, int y0, int x1,
                        int y1) {
  SensorInput in;
  in.depth_m.create(cam.height, cam.width, CV_32FC1);
  in.ids.create(cam.height, cam.width, CV_32SC1);
  in.normals = cv::Mat(cam.height, cam.width, CV_32FC3, cv::Scalar(0, 0, -1));
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const bool fg = u >= x0 && u < x1 && v >= y0 && v < y1;
      in.depth_m.at<float>(v, u) = fg ? z_fg : z_bg;
      in.ids.at<int>(v, u) = fg ? 2 : (z_bg > 0 ? 1 : -1);
    }
  }
  return in;
}

/// Discontinuity pixels computed independently of the model: an 8-neighbour with another
/// depth (the scenes here have exact steps only at object boundaries).
cv::Mat discontinuities(const cv::Mat& depth) {
  cv::Mat d(depth.size(), CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const int x = u + du, y = v + dv;
          if (x < 0 || y < 0 || x >= depth.cols || y >= depth.rows) continue;
          if (depth.at<float>(y, x) != depth.at<float>(v, u)) d.at<std::uint8_t>(v, u) = 1;
        }
      }
    }
  }
  return d;
}

/// Chebyshev distance to the nearest set pixel of @p d, capped at cap.
int distanceTo(const cv::Mat& d, int u, int v, int cap) {
  for (int r = 0; r < cap; ++r) {
    for (int y = std::max(0, v - r); y <= std::min(d.rows - 1, v + r); ++y) {
      for (int x = std::max(0, u - r); x <= std::min(d.cols - 1, u + r); ++x) {
        if (d.at<std::uint8_t>(y, x)) return r;
      }
    }
  }
  return cap;
}

struct Stats {
  double mean = 0, std = 0;
  long n = 0;
};

Stats statsOf(const std::function<bool(int, int, double&)>& sample, int w, int h) {
  double s = 0, s2 = 0;
  long n = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      double x;
      if (!sample(u, v, x)) continue;
      s += x, s2 += x * x, ++n;
    }
  }
  Stats st;
  st.n = n;
  if (n > 1) {
    st.mean = s / n;
    st.std = std::sqrt(std::max(0.0, (s2 - s * s / n) / (n - 1)));
  }
  return st;
}

bool identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  const std::size_t rowBytes = a.cols * a.elemSize();
  for (int v = 0; v < a.rows; ++v) {
    if (std::memcmp(a.ptr(v), b.ptr(v), rowBytes) != 0) return false;
  }
  return true;
}

std::string invalidArgumentOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("<another exception: ") + e.what() + ">";
  }
  return "<no exception>";
}

// ---------------------------------------------------------------------------------------

TEST(SensorParams, DefaultsMatchConfig) {
  const Config config =
      Config::loadDefaults(std::filesystem::path(SIMULCAP_SOURCE_DIR) / "configs/default.jsonc");
  const SensorParams c = SensorParams::fromConfig(config);
  const SensorParams d;
  EXPECT_EQ(c.depth_scale, d.depth_scale);
  EXPECT_EQ(c.min_range_m, d.min_range_m);
  EXPECT_EQ(c.max_range_m, d.max_range_m);
  EXPECT_EQ(c.max_incidence_deg, d.max_incidence_deg);
  EXPECT_EQ(c.axial_base_m, d.axial_base_m);
  EXPECT_EQ(c.axial_quadratic_per_m2, d.axial_quadratic_per_m2);
  EXPECT_EQ(c.axial_z0_m, d.axial_z0_m);
  EXPECT_EQ(c.axial_angle_m, d.axial_angle_m);
  EXPECT_EQ(c.lateral_base_px, d.lateral_base_px);
  EXPECT_EQ(c.lateral_angle_px, d.lateral_angle_px);
  EXPECT_EQ(c.lateral_band_px, d.lateral_band_px);
  EXPECT_EQ(c.edge_depth_jump_m, d.edge_depth_jump_m);
  EXPECT_EQ(c.flying_pixel_fraction, d.flying_pixel_fraction);
  EXPECT_EQ(c.color_sigma, d.color_sigma);
  EXPECT_EQ(d.validate(), "");
  // Every key of the section is read (none is left unused by fromConfig).
  EXPECT_EQ(config.get<OrderedJson>("sensor").size(), 14u);
}

TEST(SensorParams, ConfigOverridesAndRejectsBadValues) {
  Config config =
      Config::loadDefaults(std::filesystem::path(SIMULCAP_SOURCE_DIR) / "configs/default.jsonc");
  config.set("sensor.color_sigma=5");
  config.set("sensor.lateral_band_px=3");
  const SensorParams p = SensorParams::fromConfig(config);
  EXPECT_EQ(p.color_sigma, 5.0f);
  EXPECT_EQ(p.lateral_band_px, 3);
  config.set("sensor.max_incidence_deg=90");
  try {
    SensorParams::fromConfig(config);
    ADD_FAILURE() << "no error for max_incidence_deg = 90";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor.max_incidence_deg"), std::string::npos)
        << e.what();
  }
}

TEST(SensorParams, Formulas) {
  const SensorParams p;
  // sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 facing the camera.
  EXPECT_NEAR(p.axialSigma(1.0, 0.0), 0.0012 + 0.0019 * 0.36, 1e-9);
  EXPECT_NEAR(p.axialSigma(2.5, 0.0), 0.0012 + 0.0019 * 2.1 * 2.1, 1e-9);
  const double t70 = 70 * kDeg;
  EXPECT_NEAR(p.axialSigma(2.0, t70),
              0.0012 + 0.0019 * 1.6 * 1.6 +
                  0.0001 / std::sqrt(2.0) * t70 * t70 / ((kPi / 2 - t70) * (kPi / 2 - t70)),
              1e-7);
  EXPECT_NEAR(p.lateralSigmaPx(0.0), 0.8, 1e-6);
  EXPECT_NEAR(p.lateralSigmaPx(75 * kDeg), 0.8 + 0.035 * 5.0, 1e-6);
  // The pi/2 - theta guard: beyond the limit the angle is clamped, never infinite.
  EXPECT_EQ(p.axialSigma(1.0, kPi / 2), p.axialSigma(1.0, 75 * kDeg));
  EXPECT_EQ(p.lateralSigmaPx(kPi / 2), p.lateralSigmaPx(75 * kDeg));
  EXPECT_TRUE(std::isfinite(p.axialSigma(1.0, 10.0)));
}

/// Fronto-parallel plane at depth z (every pixel measured, no edges): the depth noise
/// standard deviation matches sigma(z).
void checkFrontoParallel(double z) {
  const PinholeCamera cam = makeCamera(320, 240);
  const SensorInput in = tiltedPlane(cam, z, 0.0);
  const SensorParams p;
  const SensorDepthFrame out = simulateSensorDepth(in, cam, p, 12345, 3);
  ASSERT_EQ(out.depth_raw.type(), CV_16UC1);
  ASSERT_EQ(cv::countNonZero(out.depth_raw), cam.width * cam.height);
  EXPECT_EQ(cv::countNonZero(out.flags), 0);  // no edges, nothing dropped
  // Predicted: the per-pixel sigma (off-axis pixels see the plane at up to ~20 degrees; the
  // angle term adds < 0.1%); rms over the image.
  double pred2 = 0;
  const Eigen::Vector3d n(0, 0, -1);
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const double s = nguyenAxialSigma(z, incidence(cam, u, v, n));
      pred2 += s * s;
    }
  }
  const double predicted = std::sqrt(pred2 / (cam.width * cam.height));
  const Stats pre = statsOf(
      [&](int u, int v, double& x) {
        x = out.depth_m.at<float>(v, u) - in.depth_m.at<float>(v, u);
        return true;
      },
      cam.width, cam.height);
  const Stats quant = statsOf(
      [&](int u, int v, double& x) {
        x = out.depth_raw.at<std::uint16_t>(v, u) / p.depth_scale - in.depth_m.at<float>(v, u);
        return true;
      },
      cam.width, cam.height);
  std::printf(
      "[ sensor ] z = %.2f m: predicted sigma %.3f mm, measured %.3f mm before quantisation, "
      "%.3f mm after (%ld pixels), mean residual %.4f mm\n",
      z, 1e3 * predicted, 1e3 * pre.std, 1e3 * quant.std, pre.n, 1e3 * pre.mean);
  EXPECT_NEAR(pre.std / predicted, 1.0, 0.05) << "z = " << z;
  EXPECT_NEAR(quant.std / predicted, 1.0, 0.20) << "z = " << z;
  EXPECT_LT(std::abs(pre.mean), 0.05 * predicted) << "noise must be zero-mean";
  // Independent per pixel: horizontal and vertical neighbours uncorrelated.
  for (const auto& [du, dv] : {std::pair{1, 0}, std::pair{0, 1}}) {
    double sxy = 0;
    long pairs = 0;
    for (int v = 0; v + dv < cam.height; ++v) {
      for (int u = 0; u + du < cam.width; ++u, ++pairs) {
        sxy += (out.depth_m.at<float>(v, u) - in.depth_m.at<float>(v, u) - pre.mean) *
               (out.depth_m.at<float>(v + dv, u + du) - in.depth_m.at<float>(v + dv, u + du) -
                pre.mean);
      }
    }
    EXPECT_LT(std::abs(sxy / pairs) / (pre.std * pre.std), 0.03) << "neighbour correlation";
  }
}

TEST(SensorDepth, AxialSigmaFrontoParallelAt1m) { checkFrontoParallel(1.0); }
TEST(SensorDepth, AxialSigmaFrontoParallelAt2_5m) { checkFrontoParallel(2.5); }

TEST(SensorDepth, AxialSigmaGrowsWithIncidence) {
  // A plane at 70 degrees, 1 m: sigma_z = 1.88 mm + 1.23 mm angle term.
  const PinholeCamera cam = makeCamera(64, 64);
  const double tilt = 70 * kDeg;
  const SensorInput in = tiltedPlane(cam, 1.0, tilt);
  const SensorParams p;
  const SensorDepthFrame out = simulateSensorDepth(in, cam, p, 7, 0);
  ASSERT_EQ(cv::countNonZero(out.depth_raw), cam.width * cam.height);
  EXPECT_EQ(cv::countNonZero(out.flags), 0);  // steps between neighbours < 5 cm: no edges
  const Eigen::Vector3d n(std::sin(tilt), 0.0, -std::cos(tilt));
  double flat2 = 0, pred2 = 0;
  const Stats norm = statsOf(
      [&](int u, int v, double& x) {
        const double z = in.depth_m.at<float>(v, u);
        const double s = nguyenAxialSigma(z, incidence(cam, u, v, n));
        pred2 += s * s;
        flat2 += nguyenAxialSigma(z, 0.0) * nguyenAxialSigma(z, 0.0);
        x = (out.depth_m.at<float>(v, u) - z) / s;
        return true;
      },
      cam.width, cam.height);
  const int n_px = cam.width * cam.height;
  std::printf(
      "[ sensor ] 70 deg plane at 1 m: rms predicted sigma %.3f mm (%.3f mm without the angle "
      "term), measured / predicted %.3f\n",
      1e3 * std::sqrt(pred2 / n_px), 1e3 * std::sqrt(flat2 / n_px), norm.std);
  EXPECT_NEAR(norm.std, 1.0, 0.08);
}

TEST(SensorDepth, GrazingPlaneHasNoMeasurement) {
  const PinholeCamera cam = makeCamera(48, 48);
  const SensorParams p;
  // 80 degrees: every pixel sees the plane at 76.6..83.4 degrees > 75.
  const SensorDepthFrame grazing =
      simulateSensorDepth(tiltedPlane(cam, 1.5, 80 * kDeg), cam, p, 1, 0);
  EXPECT_EQ(cv::countNonZero(grazing.depth_raw), 0);
  EXPECT_EQ(cv::countNonZero(grazing.depth_m), 0);
  cv::Mat dropped;
  cv::compare(grazing.flags, cv::Scalar(kSensorDroppedIncidence), dropped, cv::CMP_EQ);
  EXPECT_EQ(cv::countNonZero(dropped), cam.width * cam.height);
  // The same geometry at 70 degrees (66.6..73.4) is measured everywhere.
  const SensorDepthFrame steep =
      simulateSensorDepth(tiltedPlane(cam, 1.5, 70 * kDeg), cam, p, 1, 0);
  EXPECT_EQ(cv::countNonZero(steep.depth_raw), cam.width * cam.height);
  // The limit is a parameter: at 85 degrees allowed, the 80 degree plane is measured.
  SensorParams wide = p;
  wide.max_incidence_deg = 85.0f;
  const SensorDepthFrame allowed =
      simulateSensorDepth(tiltedPlane(cam, 1.5, 80 * kDeg), cam, wide, 1, 0);
  EXPECT_EQ(cv::countNonZero(allowed.depth_raw), cam.width * cam.height);
}

TEST(SensorDepth, RangeLimitsAndQuantisation) {
  const PinholeCamera cam = makeCamera(40, 30);
  const SensorParams p;
  EXPECT_EQ(
      cv::countNonZero(simulateSensorDepth(tiltedPlane(cam, 0.3, 0.0), cam, p, 1, 0).depth_raw), 0);
  EXPECT_EQ(
      cv::countNonZero(simulateSensorDepth(tiltedPlane(cam, 9.0, 0.0), cam, p, 1, 0).depth_raw), 0);
  const SensorDepthFrame out = simulateSensorDepth(tiltedPlane(cam, 2.0, 0.0), cam, p, 1, 0);
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const double z = out.depth_m.at<float>(v, u);
      ASSERT_EQ(out.depth_raw.at<std::uint16_t>(v, u), std::lround(z * 1000.0));
    }
  }
}

TEST(SensorDepth, DeterministicPerSeedAndFrame) {
  const PinholeCamera cam = makeCamera(160, 120);
  const SensorInput in = squareScene(cam, 1.5f, 3.0f, 40, 30, 120, 90);
  const SensorParams p;
  const SensorDepthFrame a = simulateSensorDepth(in, cam, p, 42, 7);
  const SensorDepthFrame other = simulateSensorDepth(in, cam, p, 42, 3);  // another frame first
  const SensorDepthFrame b = simulateSensorDepth(in, cam, p, 42, 7);
  EXPECT_TRUE(identical(a.depth_raw, b.depth_raw));
  EXPECT_TRUE(identical(a.depth_m, b.depth_m));
  EXPECT_TRUE(identical(a.flags, b.flags));
  EXPECT_TRUE(identical(a.offset, b.offset));
  // One thread gives the same frame as many.
  SensorDepthFrame single;
  tbb::task_arena(1).execute([&] { single = simulateSensorDepth(in, cam, p, 42, 7); });
  EXPECT_TRUE(identical(a.depth_m, single.depth_m));
  EXPECT_TRUE(identical(a.flags, single.flags));
  // Another frame or another seed: different noise almost everywhere.
  cv::Mat diff;
  cv::compare(a.depth_m, other.depth_m, diff, cv::CMP_NE);
  EXPECT_GT(cv::countNonZero(diff), 0.9 * cam.width * cam.height);
  const SensorDepthFrame seeded = simulateSensorDepth(in, cam, p, 43, 7);
  cv::compare(a.depth_m, seeded.depth_m, diff, cv::CMP_NE);
  EXPECT_GT(cv::countNonZero(diff), 0.9 * cam.width * cam.height);

  const cv::Mat color(cam.height, cam.width, CV_8UC3, cv::Scalar(90, 128, 200));
  const cv::Mat c1 = simulateSensorColor(color, p, 42, 7);
  EXPECT_TRUE(identical(c1, simulateSensorColor(color, p, 42, 7)));
  cv::Mat c8 = simulateSensorColor(color, p, 42, 8), cdiff;
  cv::compare(c1.reshape(1), c8.reshape(1), cdiff, cv::CMP_NE);
  EXPECT_GT(cv::countNonZero(cdiff), 0.5 * 3 * cam.width * cam.height);
}

TEST(SensorDepth, SilhouetteEdgesJitterAndFly) {
  const PinholeCamera cam = makeCamera(320, 240);
  const float zf = 1.5f, zb = 3.0f;
  const SensorInput in = squareScene(cam, zf, zb, 60, 40, 260, 200);
  const SensorParams p;
  const SensorDepthFrame out = simulateSensorDepth(in, cam, p, 2024, 11);
  const cv::Mat disc = discontinuities(in.depth_m);
  const double sf = p.axialSigma(zf, 0.0), sb = p.axialSigma(zb, 0.0);

  long interior = 0, band = 0, shifted = 0, bleedOut = 0, bleedIn = 0, flying = 0, flagged = 0;
  double du2 = 0;
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const int dist = distanceTo(disc, u, v, p.lateral_band_px + 2);
      const std::uint8_t f = out.flags.at<std::uint8_t>(v, u);
      const auto off = out.offset.at<cv::Vec<schar, 2>>(v, u);
      const float clean = in.depth_m.at<float>(v, u);
      const float z = out.depth_m.at<float>(v, u);
      if (f & kSensorFlying) ++flagged;
      if (dist > p.lateral_band_px) {
        // Far from every edge: never shifted, never flying, only axial noise.
        ++interior;
        ASSERT_EQ(f, 0) << "interior pixel (" << u << ", " << v << ") flagged";
        ASSERT_EQ(off[0], 0);
        ASSERT_EQ(off[1], 0);
        ASSERT_LT(std::abs(z - clean), 6.0 * p.axialSigma(clean, 0.0)) << u << ", " << v;
        continue;
      }
      ++band;
      ASSERT_TRUE(f & kSensorEdgeBand) << u << ", " << v;
      if (f & kSensorShifted) ++shifted;
      du2 += double(off[0]) * off[0];
      const bool nearFg = std::abs(z - zf) < 6 * sf, nearBg = std::abs(z - zb) < 6 * sb;
      if (clean == zb && nearFg) ++bleedOut;  // background pixel reads the square
      if (clean == zf && nearBg) ++bleedIn;   // square pixel reads the wall
      if (z > zf + 6 * sf && z < zb - 6 * sb) {
        ++flying;
        ASSERT_TRUE(f & kSensorFlying) << "depth between the surfaces without the flag";
      }
    }
  }
  const double sigmaShift = std::sqrt(du2 / band);
  const double expectShift = std::sqrt(0.8 * 0.8 + 1.0 / 12.0);  // sigma_L rounded to pixels
  std::printf(
      "[ sensor ] square edges: %ld band pixels, %ld shifted, %ld background->square, "
      "%ld square->background, %ld flying between the surfaces (%ld flagged), "
      "%ld interior untouched; rms du %.3f px (expected %.3f)\n",
      band, shifted, bleedOut, bleedIn, flying, flagged, interior, sigmaShift, expectShift);
  EXPECT_GT(interior, 30000);
  EXPECT_GT(shifted, 0.6 * band);  // 1 - P(round(0.8 g) = 0)^2 = 0.78
  const long perimeter = 2 * (200 + 160);
  EXPECT_GT(bleedOut, 0.05 * perimeter);
  EXPECT_GT(bleedIn, 0.05 * perimeter);
  EXPECT_GT(flying, 0.05 * perimeter);
  EXPECT_NEAR(sigmaShift / expectShift, 1.0, 0.15);
}

TEST(SensorDepth, FlyingPixelFraction) {
  const PinholeCamera cam = makeCamera(320, 240);
  const float zf = 1.5f, zb = 3.0f;
  const SensorInput in = squareScene(cam, zf, zb, 60, 40, 260, 200);
  SensorParams p;
  p.lateral_base_px = 0.0f;  // no shifts: the flying share of the step pixels is exact
  p.lateral_angle_px = 0.0f;
  const cv::Mat disc = discontinuities(in.depth_m);
  const long stepPixels = cv::countNonZero(disc);
  const SensorDepthFrame out = simulateSensorDepth(in, cam, p, 5, 0);
  cv::Mat fly;
  cv::bitwise_and(out.flags, cv::Scalar(kSensorFlying), fly);
  const long flying = cv::countNonZero(fly);
  std::printf("[ sensor ] flying pixels: %ld of %ld step pixels (fraction %.3f, configured %.2f)\n",
              flying, stepPixels, double(flying) / stepPixels, p.flying_pixel_fraction);
  EXPECT_NEAR(double(flying) / stepPixels, p.flying_pixel_fraction, 0.2 * p.flying_pixel_fraction);
  cv::Mat offStep;
  cv::bitwise_and(fly, 1 - disc, offStep);
  EXPECT_EQ(cv::countNonZero(offStep), 0) << "flying pixels only at depth steps";

  // Without flying pixels and shifts every pixel is its own surface plus axial noise.
  p.flying_pixel_fraction = 0.0f;
  const SensorDepthFrame clean = simulateSensorDepth(in, cam, p, 5, 0);
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const float z0 = in.depth_m.at<float>(v, u);
      ASSERT_LT(std::abs(clean.depth_m.at<float>(v, u) - z0), 6 * p.axialSigma(z0, 0.0));
    }
  }
}

TEST(SensorDepth, SilhouetteAgainstNothingHasNoFlyingPixels) {
  const PinholeCamera cam = makeCamera(160, 120);
  const SensorInput in = squareScene(cam, 1.5f, 0.0f, 40, 30, 120, 90);
  const SensorParams p;
  const SensorDepthFrame out = simulateSensorDepth(in, cam, p, 9, 1);
  long grown = 0;
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const float z = out.depth_m.at<float>(v, u);
      ASSERT_EQ(out.flags.at<std::uint8_t>(v, u) & kSensorFlying, 0);
      if (z != 0.0f) {
        ASSERT_LT(std::abs(z - 1.5f), 6 * p.axialSigma(1.5, 0.0));
      }
      if (z != 0.0f && in.depth_m.at<float>(v, u) == 0.0f) ++grown;
    }
  }
  EXPECT_GT(grown, 0) << "the silhouette never grows outwards";
}

void checkColorSigma(float sigma) {
  SensorParams p;
  p.color_sigma = sigma;
  const cv::Mat grey(256, 256, CV_8UC3, cv::Scalar(128, 128, 128));
  const cv::Mat noisy = simulateSensorColor(grey, p, 77, 5);
  ASSERT_EQ(noisy.type(), CV_8UC3);
  for (int c = 0; c < 3; ++c) {
    const Stats s = statsOf(
        [&](int u, int v, double& x) {
          x = noisy.at<cv::Vec3b>(v, u)[c];
          return true;
        },
        grey.cols, grey.rows);
    // Rounding to integers adds 1/12 to the variance.
    const double expected = std::sqrt(double(sigma) * sigma + 1.0 / 12.0);
    std::printf("[ sensor ] colour sigma %.1f channel %d: measured %.3f (expected %.3f)\n", sigma,
                c, s.std, expected);
    EXPECT_NEAR(s.std / expected, 1.0, 0.03);
    EXPECT_NEAR(s.mean, 128.0, 5.0 * expected / std::sqrt(double(s.n)));  // 5 std errors
  }
}

TEST(SensorColor, NoiseHasConfiguredSigma) {
  checkColorSigma(2.0f);
  checkColorSigma(6.0f);
  SensorParams p;
  p.color_sigma = 0.0f;
  const cv::Mat img(20, 30, CV_8UC3, cv::Scalar(3, 100, 250));
  EXPECT_TRUE(identical(simulateSensorColor(img, p, 1, 1), img));
  // Clamped: a white image stays in range and loses brightness only through the clamp.
  p.color_sigma = 4.0f;
  const cv::Mat white(64, 64, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar mean = cv::mean(simulateSensorColor(white, p, 1, 1));
  EXPECT_LT(mean[0], 255.0);
  EXPECT_GT(mean[0], 250.0);
}

TEST(SensorModel, BadInputThrowsNamingTheProblem) {
  const PinholeCamera cam = makeCamera(12, 10);
  const SensorParams p;
  auto run = [&](const SensorInput& in) {
    return invalidArgumentOf([&] { simulateSensorDepth(in, cam, p, 1, 0); });
  };
  auto contains = [](const std::string& msg, const std::string& part) {
    return msg.find(part) != std::string::npos;
  };
  const SensorInput good = tiltedPlane(cam, 1.0, 0.0);
  EXPECT_EQ(run(good), "<no exception>");

  SensorInput in = good;
  in.normals = cv::Mat(10, 11, CV_32FC3, cv::Scalar(0, 0, -1));
  std::string msg = run(in);
  EXPECT_TRUE(contains(msg, "normals") && contains(msg, "size mismatch")) << msg;

  in = good;
  in.depth_m = good.depth_m.clone();
  in.depth_m.at<float>(2, 3) = std::numeric_limits<float>::quiet_NaN();
  msg = run(in);
  EXPECT_TRUE(contains(msg, "NaN") && contains(msg, "(3, 2)")) << msg;

  in.depth_m.at<float>(2, 3) = -1.0f;
  msg = run(in);
  EXPECT_TRUE(contains(msg, "negative") && contains(msg, "(3, 2)")) << msg;

  in.depth_m.at<float>(2, 3) = std::numeric_limits<float>::infinity();
  EXPECT_TRUE(contains(run(in), "infinite"));

  in = good;
  in.depth_m = cv::Mat(10, 13, CV_32FC1, cv::Scalar(1.0f));
  msg = run(in);
  EXPECT_TRUE(contains(msg, "depth") && contains(msg, "size mismatch")) << msg;

  in = good;
  in.depth_m = cv::Mat(10, 12, CV_16UC1, cv::Scalar(1000));
  EXPECT_TRUE(contains(run(in), "CV_32FC1")) << run(in);

  in = good;
  in.normals = good.normals.clone();
  in.normals.at<cv::Vec3f>(4, 5) = cv::Vec3f(0, 0, 0);
  msg = run(in);
  EXPECT_TRUE(contains(msg, "normal") && contains(msg, "(5, 4)")) << msg;

  in = good;
  in.incidence_rad = cv::Mat(10, 12, CV_32FC1, cv::Scalar(0));
  EXPECT_TRUE(contains(run(in), "not both")) << run(in);
  in.normals = cv::Mat();
  EXPECT_EQ(run(in), "<no exception>");
  in.incidence_rad.at<float>(1, 1) = 2.0f;
  EXPECT_TRUE(contains(run(in), "incidence_rad at pixel (1, 1)")) << run(in);
  in.incidence_rad = cv::Mat();
  EXPECT_TRUE(contains(run(in), "neither")) << run(in);

  in = good;
  in.ids = cv::Mat(9, 12, CV_32SC1, cv::Scalar(0));
  EXPECT_TRUE(contains(run(in), "ids")) << run(in);
  in.ids = cv::Mat(10, 12, CV_32FC1, cv::Scalar(0));
  EXPECT_TRUE(contains(run(in), "ids must be")) << run(in);

  in = good;
  SensorParams bad = p;
  bad.max_incidence_deg = 90.0f;
  msg = invalidArgumentOf([&] { simulateSensorDepth(in, cam, bad, 1, 0); });
  EXPECT_TRUE(contains(msg, "sensor.max_incidence_deg")) << msg;

  msg = invalidArgumentOf([&] { simulateSensorColor(cv::Mat(4, 4, CV_8UC1), p, 1, 0); });
  EXPECT_TRUE(contains(msg, "CV_8UC3")) << msg;
}

}  // namespace
}  // namespace simulcap
