#pragma once
/// @file SynthRender.h
/// @brief The renderer of the synthetic RGBD generator: one camera view of a scene of
/// triangle meshes (body, garments, floor, wall) as a Kinect-like camera sees it.
///
/// World frame (the body model's): metres, y up, floor at y = 0, the subject near the
/// origin facing +z. Camera frame: OpenCV's (x right, y down, z forward), see
/// datasets/README.md.
///
/// renderSynthView() produces the CLEAN view:
///   1. Every surface is drawn into one z-buffer with the libcore Rasterizer
///      (render/Rasterizer.h), layer id = the surface's index in the list, with back-face
///      culling per surface (closed body: on; open garments, whose inside shows through a
///      sleeve or a collar: off, double-sided).
///   2. Per pixel, from the face and the perspective-correct barycentrics:
///        - the world point p = sum_k b_k x_k and its pattern coordinate (the same sum over
///          SynthSurface::patternPoints when given, else p);
///        - the geometric normal n_g = (x1 - x0) x (x2 - x0) / |.| and, for kSmooth, the
///          interpolated vertex normal n_s = normalize(sum_k b_k n_k) (the mesh's normals, or
///          area-weighted ones computed from its positions when it has none);
///        - double-sided surfaces seen from behind (n_g . ray > 0) have both normals flipped,
///          so the normal always faces the camera side that is seen.
///   3. Lambertian shading with one directional light plus ambient, in linear RGB:
///        c = albedo * pattern(p) * (ambient + intensity * max(0, n . l)),
///      l the world direction toward the light; then sRGB encoding (IEC 61966-2-1) to 8 bit,
///      BGR channel order (OpenCV's, as TestScene and RgbdSequenceWriter use).
///   4. The printed pattern multiplies the albedo by a scalar, 1 on "even" cells and
///      1 - patternContrast on "odd" ones, so only brightness changes and the hue (the
///      chromaticity the pipeline segments garments by, paper Sec. 3) stays the same.
///        kStripes: cell = floor(dot(q, patternAxis) / patternPeriodM)
///        kChecker: cell = floor(q.x / P) + floor(q.y / P) + floor(q.z / P)
///      q the pattern coordinate.
///
/// makeSensorFrame() then applies the Kinect noise model (camera/SensorModel.h) to the clean
/// view: depth from simulateSensorDepth with the surface indices as object ids (so every
/// boundary between two surfaces is an edge, a triangle boundary is not), colour from
/// simulateSensorColor.
///
/// Deterministic: the output depends only on the inputs (no global state; the TBB loop over
/// rows writes each pixel from that pixel's inputs alone, so the thread count does not
/// matter; the rasterizer itself is single-threaded and order-deterministic).

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

#include "camera/PinholeCamera.h"
#include "camera/SensorModel.h"
#include "mesh/TriMesh.h"

namespace simulcap {

/// Printed patterns of SynthSurface (see the file comment, step 4).
enum class SynthPattern : std::uint8_t { kStripes, kChecker };

/// Normals used for shading and written to SynthView::normals.
enum class SynthNormals : std::uint8_t {
  kSmooth,  ///< interpolated vertex normals (mesh normals, or computed when it has none)
  kFlat,    ///< the face's geometric normal
};

/// One mesh of the scene with its appearance.
struct SynthSurface {
  const TriMesh* mesh = nullptr;   ///< world coordinates; must outlive the call
  std::uint8_t label = 0;          ///< 0 background, 1 upper cloth, 2 lower cloth, 3 skin
  Vec3f albedo{0.5f, 0.5f, 0.5f};  ///< linear RGB in [0, 1]
  float patternContrast = 0.0f;    ///< in [0, 1]; 0 = uniform albedo
  float patternPeriodM = 0.05f;    ///< cell size of the pattern, metres (> 0)
  SynthPattern pattern = SynthPattern::kStripes;
  Vec3f patternAxis{0.0f, 1.0f, 0.0f};  ///< kStripes: stripes across this axis (normalised)
  /// Optional per-vertex pattern coordinates (vertices.size() of them), e.g. the garment's
  /// rest-shape positions, so the print moves with the cloth; null = world positions.
  const std::vector<Vec3f>* patternPoints = nullptr;
  bool backFaceCulling = false;  ///< true for closed meshes (body); false = double-sided
  SynthNormals normals = SynthNormals::kSmooth;
};

/// A directional light plus ambient; linear units (albedo 1 facing the light gives
/// ambient + intensity).
struct SynthLighting {
  Vec3f towardLight{0.3f, 0.8f, 0.6f};  ///< world direction from the surface to the light
  float intensity = 0.75f;              ///< >= 0
  float ambient = 0.3f;                 ///< >= 0
};

/// A camera pose.
struct SynthCameraPose {
  Eigen::Matrix4f worldToCamera = Eigen::Matrix4f::Identity();  ///< rigid, p_cam = T p_world

  /// @brief The inverse transform (camera to world).
  Eigen::Matrix4f cameraToWorld() const;
  /// @brief The camera centre in world coordinates.
  Vec3f centre() const;
};

/// @brief World -> OpenCV-camera pose of a camera at @p eye looking at @p target, image "up"
/// (-y of the camera) as close to @p up as possible. Throws std::invalid_argument if eye and
/// target coincide or the view direction is parallel to @p up.
SynthCameraPose lookAt(const Vec3f& eye, const Vec3f& target, const Vec3f& up = Vec3f::UnitY());

/// @brief The main camera: at (0, heightM, +distanceM) in front of the subject, looking at
/// (0, targetHeightM, 0) (the chest).
SynthCameraPose mainCameraPose(float distanceM = 2.3f, float heightM = 1.0f,
                               float targetHeightM = 0.9f);

/// @brief The reference camera behind the subject: mainCameraPose rotated 180 degrees about
/// the world y axis, at (0, heightM, -distanceM) looking at (0, targetHeightM, 0).
SynthCameraPose backCameraPose(float distanceM = 2.3f, float heightM = 1.0f,
                               float targetHeightM = 0.9f);

/// @brief T_main_from_cam of datasets/README.md (reference/<name>/camera.json): maps points of
/// @p camera's frame to @p main's frame, main.worldToCamera * camera.cameraToWorld().
Eigen::Matrix4f mainFromCamera(const SynthCameraPose& main, const SynthCameraPose& camera);

/// Floor and walls around the subject (label 0), checkered so they are not uniform.
struct SynthEnvironment {
  float floorHalfWidthM = 4.0f;    ///< floor: x in [-w, w]
  float floorHalfDepthM = 4.0f;    ///< floor: z in [-d, d]
  float wallDistanceM = 2.0f;      ///< wall in the plane z = -wallDistanceM, facing +z
  float rearWallDistanceM = 3.0f;  ///< wall in z = +rearWallDistanceM facing -z (background
                                   ///< of the back camera); <= 0 = none
  float wallHalfWidthM = 4.0f;     ///< walls: x in [-w, w]
  float wallHeightM = 3.5f;        ///< walls: y in [0, h]
  Vec3f floorAlbedo{0.42f, 0.40f, 0.37f};
  Vec3f wallAlbedo{0.62f, 0.62f, 0.60f};
  float floorCheckerM = 0.5f, floorContrast = 0.35f;
  float wallCheckerM = 0.3f, wallContrast = 0.15f;
};

/// The environment's meshes (each walls and floor single-sided: a wall seen from behind,
/// e.g. by the back camera standing behind it, is not drawn).
struct SynthEnvironmentMeshes {
  TriMesh floor, wall, rearWall;  ///< rearWall empty when SynthEnvironment has none
  SynthEnvironment spec;

  /// @brief The surfaces to render (floor, wall, rear wall if any), label 0; they point
  /// into this object, which must outlive their use.
  std::vector<SynthSurface> surfaces() const;
};

/// @brief A rectangle centre +- halfU * axisU +- halfV * axisV, facing axisU x axisV
/// (counter-clockwise seen from that side), split into 2 n n triangles, with normals.
TriMesh makeRectangle(const Vec3f& centre, const Vec3f& axisU, const Vec3f& axisV, float halfU,
                      float halfV, int n);
/// @brief The floor y = 0, x in [-halfWidth, halfWidth], z in [-halfDepth, halfDepth],
/// facing +y.
TriMesh makeFloor(float halfWidthM, float halfDepthM, int n = 8);
/// @brief A wall in the plane z = zM, x in [-halfWidth, halfWidth], y in [0, height], facing
/// +z if @p facePlusZ else -z.
TriMesh makeWall(float zM, float halfWidthM, float heightM, bool facePlusZ, int n = 8);
/// @brief Floor and walls of @p spec. Throws std::invalid_argument on non-positive sizes.
SynthEnvironmentMeshes makeEnvironment(const SynthEnvironment& spec = {});

/// The clean render. All images have the camera's size; "nothing" pixels (no surface) have
/// depth 0, normal 0, label 0, id -1, face -1 and colour black.
struct SynthView {
  cv::Mat depthM;   ///< CV_32FC1, z along the optical axis in metres
  cv::Mat normals;  ///< CV_32FC3, unit camera-frame normals facing the seen side
  cv::Mat labels;   ///< CV_8UC1, the surface's label
  cv::Mat ids;      ///< CV_32SC1, index of the surface in the list
  cv::Mat faces;    ///< CV_32SC1, face index within that surface's mesh
  cv::Mat color;    ///< CV_8UC3, BGR, shaded and sRGB encoded, no noise
};

/// @brief Renders @p surfaces from @p worldToCamera. Throws std::invalid_argument naming the
/// problem for: invalid intrinsics, a non-rigid pose (bottom row not (0, 0, 0, 1) within
/// 1e-6, |R^T R - I| > 1e-4 or det R < 0), a null or malformed mesh, a label > 3, an albedo
/// outside [0, 1], a contrast outside [0, 1], a period <= 0, patternPoints of the wrong size,
/// or negative lighting terms.
SynthView renderSynthView(const PinholeCamera& camera, const Eigen::Matrix4f& worldToCamera,
                          const std::vector<SynthSurface>& surfaces,
                          const SynthLighting& lighting = {});
/// @brief As above with a pose.
inline SynthView renderSynthView(const PinholeCamera& camera, const SynthCameraPose& pose,
                                 const std::vector<SynthSurface>& surfaces,
                                 const SynthLighting& lighting = {}) {
  return renderSynthView(camera, pose.worldToCamera, surfaces, lighting);
}

/// What the sensor delivers for one view.
struct SynthFrame {
  cv::Mat depth;  ///< CV_16UC1, units of 1 / params.depth_scale metres (mm by default), 0 = none
  cv::Mat color;  ///< CV_8UC3, BGR with sensor noise
  cv::Mat flags;  ///< CV_8UC1, SensorFlag bits of simulateSensorDepth
};

/// @brief Frame @p frame of a sequence with seed @p seed as the sensor sees @p view
/// (camera/SensorModel.h; ids = the surface indices). Throws what simulateSensorDepth throws.
SynthFrame makeSensorFrame(const SynthView& view, const PinholeCamera& camera,
                           const SensorParams& params, std::uint64_t seed, std::int64_t frame);

/// @brief sRGB transfer function (linear [0, 1] -> encoded [0, 1]; clamped).
float linearToSrgb(float linear);
/// @brief Its inverse (encoded [0, 1] -> linear [0, 1]; clamped).
float srgbToLinear(float encoded);

}  // namespace simulcap
