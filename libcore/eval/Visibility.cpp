#include "eval/Visibility.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "eval/InputChecks.h"

namespace simulcap {
namespace {

void requireCamera(const PinholeCamera& camera, const char* function) {
  const std::string problem = camera.problem();
  if (!problem.empty()) {
    throw std::invalid_argument(std::string(function) + ": bad camera: " + problem);
  }
}

void requireScene(const std::vector<const TriMesh*>& meshes, const char* function) {
  if (meshes.empty()) throw std::invalid_argument(std::string(function) + ": no meshes");
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    if (meshes[k] == nullptr) {
      throw std::invalid_argument(std::string(function) + ": mesh " + std::to_string(k) +
                                  " is null");
    }
    const std::string problem = validateMesh(*meshes[k]);
    if (!problem.empty()) {
      throw std::invalid_argument(std::string(function) + ": mesh " + std::to_string(k) + ": " +
                                  problem);
    }
  }
}

/// p_cam = A p + t for the affine part of @p world_to_camera.
std::vector<Vec3f> toCamera(const std::vector<Vec3f>& points, const Eigen::Matrix4f& m) {
  std::vector<Vec3f> out(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    out[i] = m.topLeftCorner<3, 3>() * points[i] + m.topRightCorner<3, 1>();
  }
  return out;
}

/// Depth at which the ray from the camera centre through @p p meets the plane of @p face
/// (camera frame): s p with n . (s p - a) = 0, so z = p.z (n . a) / (n . p). Falls back to
/// @p z_buffer when the ray is (nearly) parallel to the plane or the depth is not positive.
float depthOnRay(const TriMesh& mesh, std::int32_t face, const Eigen::Matrix4f& world_to_camera,
                 const Vec3f& p, float z_buffer) {
  const Vec3i& f = mesh.faces[face];
  Eigen::Vector3d corner[3];
  for (int k = 0; k < 3; ++k) {
    corner[k] = (world_to_camera.topLeftCorner<3, 3>() * mesh.vertices[f[k]] +
                 world_to_camera.topRightCorner<3, 1>())
                    .cast<double>();
  }
  const Eigen::Vector3d n = (corner[1] - corner[0]).cross(corner[2] - corner[0]);
  const Eigen::Vector3d pd = p.cast<double>();
  const double n_p = n.dot(pd);
  if (std::abs(n_p) <= 1e-9 * n.norm() * pd.norm()) return z_buffer;
  const double z = pd.z() * n.dot(corner[0]) / n_p;
  return z > 0 && std::isfinite(z) ? float(z) : z_buffer;
}

void requireTransform(const Eigen::Matrix4f& m, const char* function) {
  if (!m.allFinite() || m.row(3) != Eigen::RowVector4f(0, 0, 0, 1)) {
    throw std::invalid_argument(std::string(function) +
                                ": world_to_camera must be finite with bottom row (0, 0, 0, 1)");
  }
}

}  // namespace

std::vector<std::uint8_t> classifyVisible(const Rasterizer& rendered,
                                          const std::vector<const TriMesh*>& meshes,
                                          const Eigen::Matrix4f& world_to_camera,
                                          const std::vector<Vec3f>& points_camera,
                                          const VisibilityOptions& options) {
  eval_detail::requireFinite(points_camera, "classifyVisible");
  const PinholeCamera& cam = rendered.camera();
  const RasterBuffers& buf = rendered.buffers();
  std::vector<std::uint8_t> mask(points_camera.size(), 0);
  for (std::size_t i = 0; i < points_camera.size(); ++i) {
    const Vec3f& p = points_camera[i];
    if (!(p.z() > options.raster.near_m)) continue;
    const Eigen::Vector2f uv = cam.project(p);
    if (!cam.contains(uv.x(), uv.y())) continue;
    // contains() keeps u in [-0.5, width - 0.5): the nearest centre lies in the image.
    const int u = std::clamp(int(std::lround(uv.x())), 0, cam.width - 1);
    const int v = std::clamp(int(std::lround(uv.y())), 0, cam.height - 1);
    const std::size_t pixel = buf.index(u, v);
    if (buf.depth[pixel] == 0.0f) {
      mask[i] = 1;  // nothing drawn there: nothing hides p
      continue;
    }
    const std::int32_t layer = buf.layer_id[pixel];
    if (layer < 0 || std::size_t(layer) >= meshes.size() || meshes[layer] == nullptr) {
      throw std::invalid_argument("classifyVisible: layer " + std::to_string(layer) +
                                  " was drawn but is not among the " +
                                  std::to_string(meshes.size()) + " meshes");
    }
    const float z_surf =
        depthOnRay(*meshes[layer], buf.face_id[pixel], world_to_camera, p, buf.depth[pixel]);
    const float tol = options.depth_tolerance_m + options.relative_tolerance * p.z();
    mask[i] = p.z() <= z_surf + tol ? 1 : 0;
  }
  return mask;
}

std::vector<std::uint8_t> visiblePoints(const PinholeCamera& camera,
                                        const std::vector<const TriMesh*>& occluders,
                                        const std::vector<Vec3f>& points,
                                        const Eigen::Matrix4f& world_to_camera,
                                        const VisibilityOptions& options) {
  requireCamera(camera, "visiblePoints");
  requireScene(occluders, "visiblePoints");
  requireTransform(world_to_camera, "visiblePoints");
  eval_detail::requireFinite(points, "visiblePoints");
  Rasterizer rasterizer(camera, options.raster);
  rasterizer.render(occluders, world_to_camera);
  return classifyVisible(rasterizer, occluders, world_to_camera, toCamera(points, world_to_camera),
                         options);
}

std::vector<std::uint8_t> visibleVertices(const PinholeCamera& camera,
                                          const std::vector<const TriMesh*>& meshes,
                                          std::size_t target,
                                          const Eigen::Matrix4f& world_to_camera,
                                          const VisibilityOptions& options) {
  if (target >= meshes.size()) {
    throw std::invalid_argument("visibleVertices: target " + std::to_string(target) +
                                " is not one of the " + std::to_string(meshes.size()) + " meshes");
  }
  requireScene(meshes, "visibleVertices");
  if (meshes[target]->vertices.empty()) {
    throw std::invalid_argument("visibleVertices: target mesh has no vertices");
  }
  return visiblePoints(camera, meshes, meshes[target]->vertices, world_to_camera, options);
}

std::vector<std::uint8_t> visibleVertices(const PinholeCamera& camera,
                                          const std::vector<const TriMesh*>& meshes,
                                          std::size_t target, const VisibilityOptions& options) {
  return visibleVertices(camera, meshes, target, Eigen::Matrix4f::Identity(), options);
}

MaskSplit splitByMask(const std::vector<std::uint8_t>& mask) {
  MaskSplit s;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    (mask[i] ? s.selected : s.unselected).push_back(int(i));
  }
  return s;
}

std::vector<Vec3f> selectPoints(const std::vector<Vec3f>& points,
                                const std::vector<std::uint8_t>& mask, bool keep) {
  if (points.size() != mask.size()) {
    throw std::invalid_argument("selectPoints: " + std::to_string(points.size()) +
                                " points but a mask of " + std::to_string(mask.size()));
  }
  std::vector<Vec3f> out;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if ((mask[i] != 0) == keep) out.push_back(points[i]);
  }
  return out;
}

TriMesh submeshOfVertices(const TriMesh& mesh, const std::vector<std::uint8_t>& vertex_mask) {
  if (vertex_mask.size() != mesh.vertices.size()) {
    throw std::invalid_argument("submeshOfVertices: mesh has " +
                                std::to_string(mesh.vertices.size()) + " vertices but the mask " +
                                std::to_string(vertex_mask.size()));
  }
  const std::string problem = validateMesh(mesh);
  if (!problem.empty()) throw std::invalid_argument("submeshOfVertices: invalid mesh: " + problem);
  std::vector<std::uint8_t> used(mesh.vertices.size(), 0);
  std::vector<Vec3i> kept;
  for (const Vec3i& f : mesh.faces) {
    if (vertex_mask[f[0]] && vertex_mask[f[1]] && vertex_mask[f[2]]) {
      kept.push_back(f);
      used[f[0]] = used[f[1]] = used[f[2]] = 1;
    }
  }
  TriMesh out;
  std::vector<int> remap(mesh.vertices.size(), -1);
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!used[i]) continue;
    remap[i] = int(out.vertices.size());
    out.vertices.push_back(mesh.vertices[i]);
    if (mesh.hasNormals()) out.normals.push_back(mesh.normals[i]);
    if (mesh.hasColors()) out.colors.push_back(mesh.colors[i]);
  }
  out.faces.reserve(kept.size());
  for (const Vec3i& f : kept) out.faces.emplace_back(remap[f[0]], remap[f[1]], remap[f[2]]);
  return out;
}

}  // namespace simulcap
