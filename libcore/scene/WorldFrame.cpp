#include "scene/WorldFrame.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "base/Error.h"
#include "base/Json.h"

namespace simulcap {

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// @brief @p n numbers of field @p key (an array of finite numbers) or InputError.
std::vector<double> numbers(const OrderedJson& j, const char* key, std::size_t n,
                            const fs::path& file) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != n) {
    throw InputError(file, std::string("field \"") + key + "\" must be an array of " +
                               std::to_string(n) + " numbers");
  }
  std::vector<double> out;
  for (const auto& v : j[key]) {
    if (!v.is_number() || !std::isfinite(v.get<double>())) {
      throw InputError(file, std::string("field \"") + key + "\" holds a value that is not a "
                                                               "finite number: " + v.dump());
    }
    out.push_back(v.get<double>());
  }
  return out;
}

}  // namespace

Eigen::Matrix4d WorldFrame::mainToWorld() const {
  Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d R = worldToMain.topLeftCorner<3, 3>();
  inv.topLeftCorner<3, 3>() = R.transpose();
  inv.topRightCorner<3, 1>() = -R.transpose() * worldToMain.topRightCorner<3, 1>();
  return inv;
}

WorldFrame worldFrameFromFloor(const FloorPlane& floor, const Eigen::Vector3d& subjectMain) {
  const Eigen::Vector3d& n = floor.normal;
  if (!n.allFinite() || std::abs(n.norm() - 1.0) > 1e-9 || !std::isfinite(floor.offset) ||
      !subjectMain.allFinite()) {
    throw std::invalid_argument("worldFrameFromFloor: the floor normal must be a finite unit "
                                "vector and the offset and subject point finite");
  }
  const Eigen::Vector3d origin = floor.project(subjectMain);
  Eigen::Vector3d toCamera = -origin;  // the camera centre is the main frame's origin
  toCamera -= toCamera.dot(n) * n;
  if (toCamera.norm() < 1e-6) {
    throw std::invalid_argument("worldFrameFromFloor: the camera stands straight above the "
                                "origin, so +z (towards the camera) is undefined");
  }
  const Eigen::Vector3d z = toCamera.normalized();
  const Eigen::Vector3d x = n.cross(z);
  WorldFrame w;
  w.floor = floor;
  w.worldToMain.setIdentity();
  w.worldToMain.block<3, 1>(0, 0) = x;
  w.worldToMain.block<3, 1>(0, 1) = n;
  w.worldToMain.block<3, 1>(0, 2) = z;
  w.worldToMain.block<3, 1>(0, 3) = origin;
  return w;
}

FloorPlane floorOfWorldToMain(const Eigen::Matrix4d& worldToMain) {
  FloorPlane p;
  p.normal = worldToMain.block<3, 1>(0, 1).normalized();
  p.offset = -p.normal.dot(worldToMain.block<3, 1>(0, 3));
  return p;
}

FloorDifference compareFloors(const FloorPlane& a, const FloorPlane& b) {
  FloorDifference d;
  const double c = std::clamp(a.normal.normalized().dot(b.normal.normalized()), -1.0, 1.0);
  d.angleDeg = std::acos(c) * 180.0 / kPi;
  d.offsetM = std::abs(a.offset - b.offset);
  return d;
}

void writeWorldFrame(const fs::path& file, const WorldFrame& frame) {
  OrderedJson j;
  j["format"] = "simulcap-floor";
  j["version"] = 1;
  j["note"] = "Main-camera coordinates (OpenCV, metres). Floor: normal . p + offset_m = 0, "
              "normal up; gravity = -normal. world_to_main (row-major 4x4) maps the world "
              "(floor) frame to the main camera: y up, floor y = 0, +z towards the camera.";
  const Eigen::Vector3d& n = frame.floor.normal;
  j["normal"] = {n.x(), n.y(), n.z()};
  j["offset_m"] = frame.floor.offset;
  const Eigen::Vector3d g = frame.gravity();
  j["gravity"] = {g.x(), g.y(), g.z()};
  std::vector<double> rows;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) rows.push_back(frame.worldToMain(r, c));
  j["world_to_main"] = rows;
  j["frame"] = frame.sourceFrame;
  j["inliers"] = frame.inliers;
  j["rms_m"] = frame.rmsM;
  writeJsonAtomic(file, j);
}

WorldFrame readWorldFrame(const fs::path& file) {
  const OrderedJson j = readJsonFile(file);
  if (!j.is_object() || jsonField<std::string>(j, "format", file) != "simulcap-floor") {
    throw InputError(file, "not a floor file (\"format\" must be \"simulcap-floor\")");
  }
  if (jsonField<int>(j, "version", file) != 1) {
    throw InputError(file, "unsupported version " + j["version"].dump() + " (this build reads 1)");
  }
  WorldFrame w;
  const std::vector<double> n = numbers(j, "normal", 3, file);
  w.floor.normal = Eigen::Vector3d(n[0], n[1], n[2]);
  if (std::abs(w.floor.normal.norm() - 1.0) > 1e-6) {
    throw InputError(file, "\"normal\" must have unit length, has " +
                               std::to_string(w.floor.normal.norm()));
  }
  w.floor.offset = jsonField<double>(j, "offset_m", file);
  const std::vector<double> m = numbers(j, "world_to_main", 16, file);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) w.worldToMain(r, c) = m[4 * r + c];
  const Eigen::Matrix3d R = w.worldToMain.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0 ||
      w.worldToMain.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) {
    throw InputError(file, "\"world_to_main\" must be a rigid transform (rotation, "
                           "translation, last row 0 0 0 1)");
  }
  const FloorDifference d = compareFloors(floorOfWorldToMain(w.worldToMain), w.floor);
  if (d.angleDeg > 1e-4 || d.offsetM > 1e-6) {
    throw InputError(file, "the floor of \"world_to_main\" (its y = 0 plane) differs from "
                           "\"normal\"/\"offset_m\" by " + std::to_string(d.angleDeg) +
                               " degrees and " + std::to_string(d.offsetM) + " m");
  }
  if (j.contains("frame")) w.sourceFrame = jsonField<int>(j, "frame", file);
  if (j.contains("inliers")) w.inliers = jsonField<int>(j, "inliers", file);
  if (j.contains("rms_m")) w.rmsM = jsonField<double>(j, "rms_m", file);
  return w;
}

}  // namespace simulcap
