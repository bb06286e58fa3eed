#include "camera/SensorModel.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "base/Error.h"
#include "config/Config.h"

namespace simulcap {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalfPi = kPi / 2.0;

using Offset = cv::Vec<schar, 2>;  ///< one CV_8SC2 pixel

// ---------------------------------------------------------------------------------------
// Counter-based randomness: every draw is a pure function of (seed, frame, pixel, stream).

/// splitmix64 finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mix with full avalanche.
inline std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Random streams of one frame; @p domain separates depth from colour draws.
class FrameRandom {
 public:
  FrameRandom(std::uint64_t seed, std::int64_t frame, std::uint64_t domain)
      : key_(mix64(mix64(seed) ^ mix64(static_cast<std::uint64_t>(frame) ^ domain))) {}

  /// @brief 64 random bits for draw @p stream (< 16) of pixel @p pixel.
  std::uint64_t bits(std::uint64_t pixel, unsigned stream) const {
    return mix64(key_ ^ mix64((pixel << 4) | stream));
  }
  /// @brief Uniform in [0, 1), 53 bits.
  double uniform(std::uint64_t pixel, unsigned stream) const {
    return static_cast<double>(bits(pixel, stream) >> 11) * 0x1p-53;
  }
  /// @brief Standard normal by Box-Muller from streams @p stream and @p stream + 1.
  double gaussian(std::uint64_t pixel, unsigned stream) const {
    const double u1 = static_cast<double>((bits(pixel, stream) >> 11) + 1) * 0x1p-53;  // (0, 1]
    const double u2 = uniform(pixel, stream + 1);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }

 private:
  std::uint64_t key_;
};

constexpr std::uint64_t kDepthDomain = 0x6465707468ull;  // "depth"
constexpr std::uint64_t kColorDomain = 0x636F6C6F72ull;  // "color"

// Depth streams (each Gaussian takes two).
constexpr unsigned kStreamLateralU = 0;
constexpr unsigned kStreamLateralV = 2;
constexpr unsigned kStreamFlyingPick = 4;
constexpr unsigned kStreamFlyingT = 5;
constexpr unsigned kStreamAxial = 6;

// ---------------------------------------------------------------------------------------

template <class T>
std::string str(T v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string sizeText(const cv::Mat& m) { return str(m.cols) + "x" + str(m.rows); }

std::string typeText(const cv::Mat& m) {
  static const char* depths[] = {"8U", "8S", "16U", "16S", "32S", "32F", "64F", "16F"};
  return std::string("CV_") + depths[m.depth()] + "C" + str(m.channels());
}

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("simulateSensorDepth: " + what);
}

std::string at(int u, int v) { return "(" + str(u) + ", " + str(v) + ")"; }

}  // namespace

// ---------------------------------------------------------------------------------------

SensorParams SensorParams::fromConfig(const Config& config) {
  SensorParams p;
  p.depth_scale = config.get<double>("sensor.depth_scale");
  p.min_range_m = config.get<float>("sensor.min_range_m");
  p.max_range_m = config.get<float>("sensor.max_range_m");
  p.max_incidence_deg = config.get<float>("sensor.max_incidence_deg");
  p.axial_base_m = config.get<float>("sensor.axial_base_m");
  p.axial_quadratic_per_m2 = config.get<float>("sensor.axial_quadratic_per_m2");
  p.axial_z0_m = config.get<float>("sensor.axial_z0_m");
  p.axial_angle_m = config.get<float>("sensor.axial_angle_m");
  p.lateral_base_px = config.get<float>("sensor.lateral_base_px");
  p.lateral_angle_px = config.get<float>("sensor.lateral_angle_px");
  p.lateral_band_px = config.get<int>("sensor.lateral_band_px");
  p.edge_depth_jump_m = config.get<float>("sensor.edge_depth_jump_m");
  p.flying_pixel_fraction = config.get<float>("sensor.flying_pixel_fraction");
  p.color_sigma = config.get<float>("sensor.color_sigma");
  const std::string problem = p.validate();
  if (!problem.empty()) throw UsageError("config: " + problem);
  return p;
}

std::string SensorParams::validate() const {
  auto finite = [](double v) { return std::isfinite(v); };
  auto nonNegative = [&](double v) { return finite(v) && v >= 0.0; };
  auto positive = [&](double v) { return finite(v) && v > 0.0; };
  if (!positive(depth_scale)) return "sensor.depth_scale must be > 0, got " + str(depth_scale);
  if (!nonNegative(min_range_m)) return "sensor.min_range_m must be >= 0, got " + str(min_range_m);
  if (!finite(max_range_m) || !(max_range_m > min_range_m)) {
    return "sensor.max_range_m must be finite and > sensor.min_range_m, got " + str(max_range_m);
  }
  if (max_range_m * depth_scale > 65535.0) {
    return "sensor.max_range_m * sensor.depth_scale must fit 16 bits (<= 65535), got " +
           str(max_range_m * depth_scale);
  }
  if (!positive(max_incidence_deg) || max_incidence_deg > 89.0f) {
    return "sensor.max_incidence_deg must be in (0, 89], got " + str(max_incidence_deg);
  }
  if (!nonNegative(axial_base_m))
    return "sensor.axial_base_m must be >= 0, got " + str(axial_base_m);
  if (!nonNegative(axial_quadratic_per_m2)) {
    return "sensor.axial_quadratic_per_m2 must be >= 0, got " + str(axial_quadratic_per_m2);
  }
  if (!finite(axial_z0_m)) return "sensor.axial_z0_m must be finite, got " + str(axial_z0_m);
  if (!nonNegative(axial_angle_m)) {
    return "sensor.axial_angle_m must be >= 0, got " + str(axial_angle_m);
  }
  if (!nonNegative(lateral_base_px)) {
    return "sensor.lateral_base_px must be >= 0, got " + str(lateral_base_px);
  }
  if (!nonNegative(lateral_angle_px)) {
    return "sensor.lateral_angle_px must be >= 0, got " + str(lateral_angle_px);
  }
  if (lateral_band_px < 0 || lateral_band_px > 127) {
    return "sensor.lateral_band_px must be in [0, 127], got " + str(lateral_band_px);
  }
  if (!positive(edge_depth_jump_m)) {
    return "sensor.edge_depth_jump_m must be > 0, got " + str(edge_depth_jump_m);
  }
  if (!finite(flying_pixel_fraction) || flying_pixel_fraction < 0.0f ||
      flying_pixel_fraction > 1.0f) {
    return "sensor.flying_pixel_fraction must be in [0, 1], got " + str(flying_pixel_fraction);
  }
  if (!nonNegative(color_sigma)) return "sensor.color_sigma must be >= 0, got " + str(color_sigma);
  return "";
}

double SensorParams::axialSigma(double z_m, double theta_rad) const {
  // Guard of the pi/2 - theta singularity: theta <= max_incidence_deg <= 89 degrees.
  const double theta = std::clamp(theta_rad, 0.0, max_incidence_deg * kPi / 180.0);
  const double dz = z_m - axial_z0_m;
  const double ratio = theta / (kHalfPi - theta);
  return axial_base_m + axial_quadratic_per_m2 * dz * dz +
         axial_angle_m / std::sqrt(z_m) * ratio * ratio;
}

double SensorParams::lateralSigmaPx(double theta_rad) const {
  const double theta = std::clamp(theta_rad, 0.0, max_incidence_deg * kPi / 180.0);
  return lateral_base_px + lateral_angle_px * theta / (kHalfPi - theta);
}

// ---------------------------------------------------------------------------------------

cv::Mat incidenceFromNormals(const cv::Mat& normals, const PinholeCamera& camera) {
  if (const std::string p = camera.problem(); !p.empty()) {
    throw std::invalid_argument("incidenceFromNormals: camera: " + p);
  }
  if (normals.type() != CV_32FC3) {
    throw std::invalid_argument(
        "incidenceFromNormals: normals must be CV_32FC3, got " +
        (normals.empty() ? std::string("an empty image") : typeText(normals)));
  }
  if (normals.cols != camera.width || normals.rows != camera.height) {
    throw std::invalid_argument("incidenceFromNormals: normals are " + sizeText(normals) +
                                " but the camera is " + str(camera.width) + "x" +
                                str(camera.height) + " (size mismatch)");
  }
  cv::Mat theta(normals.size(), CV_32FC1);
  tbb::parallel_for(
      tbb::blocked_range<int>(0, normals.rows), [&](const tbb::blocked_range<int>& r) {
        for (int v = r.begin(); v < r.end(); ++v) {
          const auto* n = normals.ptr<cv::Vec3f>(v);
          auto* out = theta.ptr<float>(v);
          const double ry = (v - camera.cy) / camera.fy;
          for (int u = 0; u < normals.cols; ++u) {
            const double rx = (u - camera.cx) / camera.fx;
            const double nx = n[u][0], ny = n[u][1], nz = n[u][2];
            const double nn = std::sqrt(nx * nx + ny * ny + nz * nz);
            if (!std::isfinite(nn) || nn == 0.0) {
              out[u] = std::numeric_limits<float>::quiet_NaN();
              continue;
            }
            const double c =
                std::abs(nx * rx + ny * ry + nz) / (nn * std::sqrt(rx * rx + ry * ry + 1.0));
            out[u] = static_cast<float>(std::acos(std::min(1.0, c)));
          }
        }
      });
  return theta;
}

SensorDepthFrame simulateSensorDepth(const SensorInput& input, const PinholeCamera& camera,
                                     const SensorParams& params, std::uint64_t seed,
                                     std::int64_t frame) {
  // ---- checks: everything is validated before anything is computed.
  if (const std::string p = camera.problem(); !p.empty()) fail("camera: " + p);
  if (const std::string p = params.validate(); !p.empty()) fail(p);
  const cv::Mat& depth = input.depth_m;
  if (depth.empty()) fail("depth image is missing");
  if (depth.type() != CV_32FC1) fail("depth must be CV_32FC1 (metres), got " + typeText(depth));
  const std::string cameraSize = str(camera.width) + "x" + str(camera.height);
  if (depth.cols != camera.width || depth.rows != camera.height) {
    fail("depth is " + sizeText(depth) + " but the camera is " + cameraSize + " (size mismatch)");
  }
  const bool haveNormals = !input.normals.empty(), haveIncidence = !input.incidence_rad.empty();
  if (haveNormals == haveIncidence) {
    fail(haveNormals ? "give normals or incidence_rad, not both"
                     : "normals or incidence_rad are required (neither given)");
  }
  if (haveNormals) {
    if (input.normals.type() != CV_32FC3) {
      fail("normals must be CV_32FC3, got " + typeText(input.normals));
    }
    if (input.normals.size() != depth.size()) {
      fail("normals are " + sizeText(input.normals) + " but depth is " + sizeText(depth) +
           " (size mismatch)");
    }
  } else {
    if (input.incidence_rad.type() != CV_32FC1) {
      fail("incidence_rad must be CV_32FC1, got " + typeText(input.incidence_rad));
    }
    if (input.incidence_rad.size() != depth.size()) {
      fail("incidence_rad is " + sizeText(input.incidence_rad) + " but depth is " +
           sizeText(depth) + " (size mismatch)");
    }
  }
  cv::Mat ids;
  if (!input.ids.empty()) {
    const int t = input.ids.type();
    if (t != CV_32SC1 && t != CV_16UC1 && t != CV_8UC1) {
      fail("ids must be CV_32SC1, CV_16UC1 or CV_8UC1, got " + typeText(input.ids));
    }
    if (input.ids.size() != depth.size()) {
      fail("ids are " + sizeText(input.ids) + " but depth is " + sizeText(depth) +
           " (size mismatch)");
    }
    if (t == CV_32SC1) {
      ids = input.ids;
    } else {
      input.ids.convertTo(ids, CV_32S);
    }
  }
  const cv::Mat theta =
      haveNormals ? incidenceFromNormals(input.normals, camera) : input.incidence_rad;
  for (int v = 0; v < depth.rows; ++v) {  // row-major: the first bad pixel is reported
    const float* z = depth.ptr<float>(v);
    const float* th = theta.ptr<float>(v);
    for (int u = 0; u < depth.cols; ++u) {
      if (std::isnan(z[u])) fail("depth at pixel " + at(u, v) + " is NaN");
      if (!std::isfinite(z[u])) fail("depth at pixel " + at(u, v) + " is infinite");
      if (z[u] < 0.0f) fail("depth at pixel " + at(u, v) + " is negative (" + str(z[u]) + ")");
      if (z[u] == 0.0f) continue;
      if (haveNormals && std::isnan(th[u])) {
        fail("normal at pixel " + at(u, v) + " is zero or not finite where depth is " + str(z[u]));
      }
      if (!haveNormals && !(th[u] >= 0.0f && th[u] <= static_cast<float>(kHalfPi) + 1e-6f)) {
        fail("incidence_rad at pixel " + at(u, v) + " is " + str(th[u]) +
             " (must be in [0, pi/2])");
      }
    }
  }

  const int W = depth.cols, H = depth.rows;
  const float jump = params.edge_depth_jump_m;
  const int band = params.lateral_band_px;

  // ---- step 1: discontinuity pixels and, per pixel, the depth across the largest step.
  cv::Mat disc(H, W, CV_8UC1, cv::Scalar(0));
  cv::Mat across(H, W, CV_32FC1, cv::Scalar(0));  // 0 = no depth step to a sampled neighbour
  tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      for (int u = 0; u < W; ++u) {
        const float zp = depth.at<float>(v, u);
        const int idp = ids.empty() ? 0 : ids.at<int>(v, u);
        bool edge = false;
        float best = 0.0f, bestStep = 0.0f;
        for (int dv = -1; dv <= 1; ++dv) {
          const int y = v + dv;
          if (y < 0 || y >= H) continue;
          for (int du = -1; du <= 1; ++du) {
            const int x = u + du;
            if ((du == 0 && dv == 0) || x < 0 || x >= W) continue;
            const float zq = depth.at<float>(y, x);
            if ((zp > 0.0f) != (zq > 0.0f)) {
              edge = true;
              continue;
            }
            if (zp == 0.0f) continue;  // neither has a sample
            const float step = std::abs(zq - zp);
            if (step > jump) {
              edge = true;
              if (step > bestStep) {  // the first of equal steps wins: a fixed order
                bestStep = step;
                best = zq;
              }
            }
            if (!ids.empty() && ids.at<int>(y, x) != idp) edge = true;
          }
        }
        disc.at<std::uint8_t>(v, u) = edge ? 1 : 0;
        across.at<float>(v, u) = best;
      }
    }
  });
  cv::Mat inBand;
  if (band > 0) {
    cv::dilate(disc, inBand,
               cv::getStructuringElement(cv::MORPH_RECT, {2 * band + 1, 2 * band + 1}),
               cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  } else {
    inBand = disc;
  }

  // ---- steps 2-7 per pixel.
  SensorDepthFrame out;
  out.depth_raw.create(H, W, CV_16UC1);
  out.depth_m.create(H, W, CV_32FC1);
  out.flags.create(H, W, CV_8UC1);
  out.offset.create(H, W, CV_8SC2);
  const FrameRandom rng(seed, frame, kDepthDomain);
  const double thetaMax = params.max_incidence_deg * kPi / 180.0;
  const double flyingFraction = params.flying_pixel_fraction;

  tbb::parallel_for(tbb::blocked_range<int>(0, H), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      auto* raw = out.depth_raw.ptr<std::uint16_t>(v);
      auto* zm = out.depth_m.ptr<float>(v);
      auto* fl = out.flags.ptr<std::uint8_t>(v);
      auto* off = out.offset.ptr<Offset>(v);
      for (int u = 0; u < W; ++u) {
        const std::uint64_t pixel = static_cast<std::uint64_t>(v) * W + u;
        std::uint8_t flags = 0;
        raw[u] = 0;
        zm[u] = 0.0f;
        off[u] = Offset(0, 0);

        // step 2: lateral noise in the edge band.
        int su = u, sv = v;
        if (inBand.at<std::uint8_t>(v, u)) {
          flags |= kSensorEdgeBand;
          const double th = depth.at<float>(v, u) > 0.0f ? theta.at<float>(v, u) : 0.0;
          const double sigmaL = params.lateralSigmaPx(th);
          auto shift = [&](unsigned stream) {
            const long d = std::lround(sigmaL * rng.gaussian(pixel, stream));
            return static_cast<int>(std::clamp<long>(d, -band, band));
          };
          su = std::clamp(u + shift(kStreamLateralU), 0, W - 1);
          sv = std::clamp(v + shift(kStreamLateralV), 0, H - 1);
          if (su != u || sv != v) flags |= kSensorShifted;
          off[u] = Offset(static_cast<schar>(su - u), static_cast<schar>(sv - v));
        }
        double z = depth.at<float>(sv, su);
        if (z <= 0.0) {
          fl[u] = flags;
          continue;
        }
        double th = theta.at<float>(sv, su);

        // step 3: flying pixel across a depth step.
        const float zOther = across.at<float>(sv, su);
        bool flying = false;
        if (zOther > 0.0f && rng.uniform(pixel, kStreamFlyingPick) < flyingFraction) {
          z += rng.uniform(pixel, kStreamFlyingT) * (zOther - z);
          th = 0.0;
          flying = true;
          flags |= kSensorFlying;
        }

        // step 4: incidence limit.
        if (!flying && th > thetaMax) {
          fl[u] = flags | kSensorDroppedIncidence;
          continue;
        }

        // step 5: axial noise.
        z += params.axialSigma(z, th) * rng.gaussian(pixel, kStreamAxial);

        // steps 6-7: range, quantisation.
        const double q = std::round(z * params.depth_scale);
        if (!(z >= params.min_range_m && z <= params.max_range_m) || q < 1.0 || q > 65535.0) {
          fl[u] = flags | kSensorDroppedRange;
          continue;
        }
        raw[u] = static_cast<std::uint16_t>(q);
        zm[u] = static_cast<float>(z);
        fl[u] = flags;
      }
    }
  });
  return out;
}

cv::Mat simulateSensorColor(const cv::Mat& color, const SensorParams& params, std::uint64_t seed,
                            std::int64_t frame) {
  if (color.empty()) throw std::invalid_argument("simulateSensorColor: colour image is missing");
  if (color.type() != CV_8UC3) {
    throw std::invalid_argument("simulateSensorColor: colour must be CV_8UC3, got " +
                                typeText(color));
  }
  if (const std::string p = params.validate(); !p.empty()) {
    throw std::invalid_argument("simulateSensorColor: " + p);
  }
  cv::Mat out(color.size(), CV_8UC3);
  const FrameRandom rng(seed, frame, kColorDomain);
  const double sigma = params.color_sigma;
  const int W = color.cols;
  tbb::parallel_for(tbb::blocked_range<int>(0, color.rows), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      const auto* in = color.ptr<cv::Vec3b>(v);
      auto* o = out.ptr<cv::Vec3b>(v);
      for (int u = 0; u < W; ++u) {
        const std::uint64_t pixel = static_cast<std::uint64_t>(v) * W + u;
        for (int c = 0; c < 3; ++c) {
          const double x = in[u][c] + sigma * rng.gaussian(pixel, 2u * c);
          o[u][c] = static_cast<std::uint8_t>(std::clamp(std::round(x), 0.0, 255.0));
        }
      }
    }
  });
  return out;
}

}  // namespace simulcap
