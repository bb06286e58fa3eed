#pragma once
/// @file SensorModel.h
/// @brief Depth + colour sensor model for the synthetic RGBD generator: turns a clean render
/// (depth in metres, normals or incidence angles, optional object ids, a shaded colour image)
/// into what a Kinect-like structured-light camera would deliver.
///
/// Source of the noise model: C. V. Nguyen, S. Izadi, D. Lovell, "Modeling Kinect Sensor
/// Noise for Improved 3D Reconstruction and Tracking", 3DIMPVT 2012 (called [N12] below).
/// The constants live in the "sensor" section of configs/default.jsonc; SensorParams'
/// defaults are the same values.
///
/// Notation: z = clean depth along the optical axis (metres); theta = incidence angle between
/// the pixel's viewing ray r = ((u - cx) / fx, (v - cy) / fy, 1) and the surface normal n,
///   theta = acos(|n . r| / (|n| |r|)),  in [0, pi/2]  (the sign of n does not matter).
/// [N12] measured theta as the rotation of a planar target against the sensor; for a pixel
/// on the optical axis the two are the same angle.
///
/// Per output pixel p = (u, v), in this order:
///
/// 1. Edges (from the CLEAN input). A pixel is a discontinuity pixel if one of its 8
///    neighbours q inside the image
///      - has a sample while p has none, or the other way round (silhouette against nothing),
///      - or both have samples and |z_p - z_q| > edge_depth_jump_m (depth step),
///      - or both have samples and ids are given and id_p != id_q (object boundary).
///    The edge band is every pixel within Chebyshev distance lateral_band_px of a
///    discontinuity pixel. Pixels outside the band are never shifted laterally.
///
/// 2. Lateral noise ([N12], pixels, independent of depth):
///      sigma_L(theta) = lateral_base_px + lateral_angle_px theta / (pi/2 - theta)
///                     = 0.8 + 0.035 theta / (pi/2 - theta)   px,
///    with theta of p (0 where p has no sample). Only inside the edge band: the sample read for
///    p is the clean sample at s = p + (du, dv), du, dv = round(sigma_L g), g ~ N(0, 1) drawn
///    independently per axis, each clamped to [-lateral_band_px, lateral_band_px] and s clamped
///    to the image. So an edge moves by about one pixel (a silhouette grows or shrinks) while
///    the interior is untouched. [N12] report sigma_L as the spread of an edge position; using
///    it for both image axes is this model's simplification. Everything below uses the sample
///    at s: its depth z_s, its incidence theta_s.
///
/// 3. Flying pixels (not in [N12]; the mixed-depth pixels every structured-light or ToF camera
///    shows at depth steps): if s has an 8-neighbour q with a sample and |z_s - z_q| >
///    edge_depth_jump_m, then with probability flying_pixel_fraction the depth becomes
///      z = z_s + t (z_q* - z_s),  t ~ U(0, 1),
///    q* being the neighbour with the largest step. A flying pixel is a mixture of two surfaces,
///    so the incidence limit does not apply to it and its axial noise uses theta = 0.
///
/// 4. Incidence limit: no measurement if theta_s > max_incidence_deg (75 by default; the
///    projected pattern is too stretched at grazing angles).
///
/// 5. Axial noise ([N12], metres, Gaussian):
///      sigma_z(z, theta) = axial_base_m + axial_quadratic_per_m2 (z - axial_z0_m)^2
///                          + axial_angle_m / sqrt(z) theta^2 / (pi/2 - theta)^2
///                        = 0.0012 + 0.0019 (z - 0.4)^2 + 0.0001 / sqrt(z) theta^2/(pi/2-theta)^2,
///      z_noisy = z + sigma_z(z, theta) g,  g ~ N(0, 1).
///    For a surface facing the camera (theta = 0) this is the design's
///    sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 (1.88 mm at 1 m, 9.58 mm at 2.5 m). [N12] give the
///    hyperbolic angle term as the large-angle (> 60 degrees) refinement; it is applied here
///    at every angle, which keeps sigma_z continuous (below 60 degrees it adds less than
///    0.4 mm / sqrt(z)).
///
/// 6. Range: no measurement if z_noisy < min_range_m or z_noisy > max_range_m.
///
/// 7. Quantisation: raw = round(z_noisy * depth_scale) (1000 = millimetres), stored as
///    uint16; 0 = no measurement.
///
/// Singularity guard: both formulas divide by pi/2 - theta. theta is clamped to
/// [0, max_incidence_deg] before either is evaluated, and validate() requires
/// max_incidence_deg <= 89, so pi/2 - theta >= 1 degree (0.01745 rad) and both terms stay
/// finite (at the 75 degree default theta / (pi/2 - theta) = 5: sigma_L = 0.975 px and the
/// angle term is 2.5 mm / sqrt(z)). Pixels beyond the limit are dropped in step 4 anyway;
/// the clamp matters only for sigma_L of a pixel that is shifted (step 2) and for
/// axialSigma()/lateralSigmaPx() called directly.
///
/// Colour: Lambertian shading is the renderer's job. Here every channel of every pixel gets
/// c' = clamp(round(c + color_sigma g), 0, 255), g ~ N(0, 1) (sensor noise, 8-bit units).
///
/// Determinism: every random draw is a counter-based hash of (seed, frame, pixel, stream)
/// (splitmix64 finaliser; a Gaussian is Box-Muller of two such draws). No generator state
/// is carried between pixels or frames, so any frame can be rendered alone with identical
/// results, and the TBB-parallel loops give the same output for every thread count.

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <string>

#include "camera/PinholeCamera.h"

namespace simulcap {

class Config;

/// @brief Constants of the sensor model; the field names are the keys of the "sensor"
/// section of configs/default.jsonc (the defaults here are the same values).
struct SensorParams {
  double depth_scale = 1000.0;             ///< raw units per metre (1000 = millimetres)
  float min_range_m = 0.4f;                ///< no measurement nearer than this
  float max_range_m = 8.0f;                ///< nor farther than this
  float max_incidence_deg = 75.0f;         ///< no measurement beyond this incidence angle
  float axial_base_m = 0.0012f;            ///< [N12] sigma_z constant term
  float axial_quadratic_per_m2 = 0.0019f;  ///< [N12] coefficient of (z - z0)^2 (m per m^2)
  float axial_z0_m = 0.4f;                 ///< [N12] z0 of the quadratic term
  float axial_angle_m = 0.0001f;           ///< [N12] coefficient of theta^2/(pi/2-theta)^2/sqrt(z)
  float lateral_base_px = 0.8f;            ///< [N12] sigma_L constant term, pixels
  float lateral_angle_px = 0.035f;         ///< [N12] coefficient of theta / (pi/2 - theta), pixels
  int lateral_band_px = 2;                 ///< lateral shifts only this close to an edge, and at
                                           ///< most this far
  float edge_depth_jump_m = 0.05f;         ///< a larger neighbour depth step is a discontinuity
  float flying_pixel_fraction = 0.2f;      ///< share of depth-step pixels that become flying
  float color_sigma = 2.0f;                ///< colour noise, 8-bit units

  /// @brief Reads the "sensor" section; throws UsageError naming the key if a value is
  /// missing, of the wrong type or out of range (see validate()).
  static SensorParams fromConfig(const Config& config);

  /// @brief Empty when usable, else the problem naming the key ("sensor.<field> ...").
  std::string validate() const;

  /// @brief Axial sigma_z(z, theta) in metres (step 5) for z > 0; theta in radians, clamped
  /// to [0, max_incidence_deg].
  double axialSigma(double z_m, double theta_rad) const;

  /// @brief Lateral sigma_L(theta) in pixels (step 2); theta clamped as above.
  double lateralSigmaPx(double theta_rad) const;
};

/// @brief The clean render the sensor looks at. All images have the camera's size.
struct SensorInput {
  cv::Mat depth_m;        ///< CV_32FC1, metres along the optical axis, 0 = nothing; required
  cv::Mat normals;        ///< CV_32FC3 camera-frame normals (any length > 0, either sign) ...
  cv::Mat incidence_rad;  ///< ... or CV_32FC1 incidence angles in [0, pi/2]; exactly one
  /// Optional CV_32SC1, CV_16UC1 or CV_8UC1 object id (layer / label, NOT the face index:
  /// a face id would make every triangle boundary an edge). Empty = depth steps only.
  cv::Mat ids;
};

/// Bits of SensorDepthFrame::flags.
enum SensorFlag : std::uint8_t {
  kSensorEdgeBand = 1,          ///< the pixel lies in the edge band (may be shifted)
  kSensorShifted = 2,           ///< the sample was read from another pixel (lateral noise)
  kSensorFlying = 4,            ///< flying pixel: depth between two surfaces
  kSensorDroppedIncidence = 8,  ///< had a sample but theta > max_incidence_deg
  kSensorDroppedRange = 16,     ///< had a sample but the noisy depth was out of range
};

/// @brief What the sensor delivers, plus what the generator may keep as ground truth.
struct SensorDepthFrame {
  cv::Mat depth_raw;  ///< CV_16UC1, units of 1 / depth_scale metres, 0 = no measurement
  cv::Mat depth_m;    ///< CV_32FC1, the noisy depth before quantisation, 0 = none
  cv::Mat flags;      ///< CV_8UC1, SensorFlag bits
  cv::Mat offset;     ///< CV_8SC2, lateral shift (du, dv) of the sample read for each pixel
};

/// @brief Incidence angle (radians, [0, pi/2]) of every pixel from camera-frame normals
/// (CV_32FC3); pixels with a zero or non-finite normal get NaN. Throws std::invalid_argument
/// on a wrong type or a size that is not the camera's.
cv::Mat incidenceFromNormals(const cv::Mat& normals, const PinholeCamera& camera);

/// @brief Steps 1-7 of the file comment for frame @p frame of a sequence with seed @p seed.
/// Throws std::invalid_argument naming the problem for: invalid camera or params, missing
/// depth, wrong image types, a size other than the camera's, both or neither of
/// normals / incidence, NaN / infinite / negative depth, or a NaN or zero normal (NaN or
/// out-of-range incidence) at a pixel with depth (the message gives the pixel).
/// Parallel over rows (TBB); the result does not depend on the thread count.
SensorDepthFrame simulateSensorDepth(const SensorInput& input, const PinholeCamera& camera,
                                     const SensorParams& params, std::uint64_t seed,
                                     std::int64_t frame);

/// @brief Colour sensor noise of the file comment on @p color (CV_8UC3, any channel order):
/// returns a new image of the same size and type. Throws std::invalid_argument on an empty
/// image or another type, or invalid params.
cv::Mat simulateSensorColor(const cv::Mat& color, const SensorParams& params, std::uint64_t seed,
                            std::int64_t frame);

}  // namespace simulcap
