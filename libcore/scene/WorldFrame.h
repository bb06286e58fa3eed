#pragma once
/// @file WorldFrame.h
/// @brief The world frame every capture stage shares, and its file `floor.json`.
///
/// World frame = floor frame (../../docs/world-frame.md): metres, y up along the floor
/// normal, the floor at y = 0, the origin on the floor under the subject (under the pelvis)
/// at the first turn-around frame, +z the horizontal direction from the subject towards the
/// main camera, x = y cross z (right-handed). `world_to_main` maps world points to the main
/// camera (OpenCV: x right, y down, z forward):
///
///   p_main = R p_world + t,   R = [x_w y_w z_w] (the world axes in main coordinates),
///   t = the world origin in main coordinates.
///
/// The floor in main coordinates is the plane n . p + d = 0 with n = y_w (unit, pointing
/// up, away from the floor) and d = -n . t, the camera's height above the floor (> 0).
/// Gravity points along -n (paper Sec. 4.2.1).

#include <Eigen/Core>
#include <filesystem>
#include <string>

namespace simulcap {

/// @brief A plane n . p + d = 0 in main-camera coordinates, n unit and pointing up (to the
/// side of the camera, so d > 0 is the camera's height above it).
struct FloorPlane {
  Eigen::Vector3d normal = Eigen::Vector3d(0, -1, 0);
  double offset = 0.0;

  /// @brief Signed height of @p p (main coordinates) above the plane.
  double height(const Eigen::Vector3d& p) const { return normal.dot(p) + offset; }
  /// @brief The point of the plane under @p p.
  Eigen::Vector3d project(const Eigen::Vector3d& p) const { return p - height(p) * normal; }
};

/// @brief The floor and the world frame it defines; what `floor.json` holds.
struct WorldFrame {
  FloorPlane floor;                                     ///< main-camera coordinates
  Eigen::Matrix4d worldToMain = Eigen::Matrix4d::Identity();
  /// Diagnostics of the floor fit (written, not needed to use the frame).
  int inliers = 0;          ///< depth points within the refinement threshold of the plane
  double rmsM = 0.0;        ///< their RMS distance to it
  int sourceFrame = 0;      ///< the sequence frame the floor was found in

  /// @brief Unit gravity direction in main coordinates (-normal).
  Eigen::Vector3d gravity() const { return -floor.normal; }
  /// @brief world_to_main^-1.
  Eigen::Matrix4d mainToWorld() const;
};

/// @brief The world frame of @p floor whose origin lies under @p subjectMain (a point of
/// the subject in main coordinates, e.g. the pelvis; its floor projection is the origin)
/// and whose +z is the horizontal direction from there towards the camera centre.
/// std::invalid_argument when the normal is not unit or finite, or the camera centre
/// stands straight above the origin (no horizontal direction to it).
WorldFrame worldFrameFromFloor(const FloorPlane& floor, const Eigen::Vector3d& subjectMain);

/// @brief The floor y = 0 of a world_to_main matrix (e.g. gt/body/info.json's), in main
/// coordinates: n = R's second column, d = -n . t.
FloorPlane floorOfWorldToMain(const Eigen::Matrix4d& worldToMain);

/// @brief Angle in degrees between two floors' normals and the difference of their
/// offsets (metres) at the main camera: the figures the floor tests and the evaluation use.
struct FloorDifference {
  double angleDeg = 0.0;
  double offsetM = 0.0;
};
FloorDifference compareFloors(const FloorPlane& a, const FloorPlane& b);

/// @brief Writes `floor.json` atomically: format "simulcap-floor", version 1, normal,
/// offset_m, gravity, world_to_main (16 numbers, row-major), and the fit's diagnostics.
void writeWorldFrame(const std::filesystem::path& file, const WorldFrame& frame);

/// @brief Reads `floor.json`; InputError naming the file and the problem when a field is
/// missing or not finite, the normal is not unit, world_to_main is not a rigid transform,
/// or its floor differs from the stated plane by more than 1e-6 (rad, m).
WorldFrame readWorldFrame(const std::filesystem::path& file);

}  // namespace simulcap
