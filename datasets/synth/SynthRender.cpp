#include "synth/SynthRender.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "render/Rasterizer.h"

namespace simulcap {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("renderSynthView: " + what);
}

bool inUnit(float x) { return x >= 0.0f && x <= 1.0f; }  // false for NaN

/// Area-weighted vertex normals of @p mesh without copying it.
std::vector<Vec3f> vertexNormals(const TriMesh& mesh) {
  std::vector<Vec3f> normals(mesh.vertices.size(), Vec3f::Zero());
  for (const Vec3i& f : mesh.faces) {
    const Vec3f& a = mesh.vertices[f[0]];
    const Vec3f n = (mesh.vertices[f[1]] - a).cross(mesh.vertices[f[2]] - a);
    for (int k = 0; k < 3; ++k) normals[f[k]] += n;
  }
  for (Vec3f& n : normals) {
    const float len = n.norm();
    n = len > 0 ? Vec3f(n / len) : Vec3f::Zero();
  }
  return normals;
}

/// One surface ready for shading.
struct PreparedSurface {
  const SynthSurface* surface = nullptr;
  std::vector<Vec3f> computedNormals;           ///< when the mesh has none (kSmooth only)
  const std::vector<Vec3f>* normals = nullptr;  ///< per-vertex normals, null for kFlat
  Vec3f axis = Vec3f::UnitY();                  ///< normalised stripe axis
};

/// The albedo factor of the pattern at pattern coordinate @p q.
float patternFactor(const PreparedSurface& ps, const Vec3f& q) {
  const SynthSurface& s = *ps.surface;
  if (!(s.patternContrast > 0.0f)) return 1.0f;
  const double inv = 1.0 / s.patternPeriodM;
  long long cell = 0;
  if (s.pattern == SynthPattern::kStripes) {
    cell = static_cast<long long>(std::floor(double(ps.axis.dot(q)) * inv));
  } else {
    for (int k = 0; k < 3; ++k) cell += static_cast<long long>(std::floor(double(q[k]) * inv));
  }
  return (cell & 1) ? 1.0f - s.patternContrast : 1.0f;
}

std::uint8_t to8(float linear) {
  return static_cast<std::uint8_t>(std::lround(255.0f * linearToSrgb(linear)));
}

}  // namespace

float linearToSrgb(float x) {
  if (!(x > 0.0f)) return 0.0f;
  if (x >= 1.0f) return 1.0f;
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

float srgbToLinear(float x) {
  if (!(x > 0.0f)) return 0.0f;
  if (x >= 1.0f) return 1.0f;
  return x <= 0.04045f ? x / 12.92f : std::pow((x + 0.055f) / 1.055f, 2.4f);
}

// ---------------------------------------------------------------------------------------
// Camera poses

Eigen::Matrix4f SynthCameraPose::cameraToWorld() const {
  const Eigen::Matrix3f r = worldToCamera.topLeftCorner<3, 3>();
  Eigen::Matrix4f inv = Eigen::Matrix4f::Identity();
  inv.topLeftCorner<3, 3>() = r.transpose();
  inv.topRightCorner<3, 1>() = -r.transpose() * worldToCamera.topRightCorner<3, 1>();
  return inv;
}

Vec3f SynthCameraPose::centre() const { return cameraToWorld().topRightCorner<3, 1>(); }

SynthCameraPose lookAt(const Vec3f& eye, const Vec3f& target, const Vec3f& up) {
  const Vec3f f = target - eye;
  if (!(f.norm() > 1e-9f) || !eye.allFinite() || !target.allFinite())
    throw std::invalid_argument("lookAt: eye and target must differ and be finite");
  const Vec3f z = f.normalized();
  const Vec3f xRaw = z.cross(up);  // camera x (right) = forward x up
  if (!(xRaw.norm() > 1e-6f * up.norm()) || !(up.norm() > 0))
    throw std::invalid_argument("lookAt: the view direction is parallel to up");
  const Vec3f x = xRaw.normalized();
  const Vec3f y = z.cross(x);  // camera y (down); x, y, z right-handed
  SynthCameraPose pose;
  Eigen::Matrix3f r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = z.transpose();
  pose.worldToCamera.topLeftCorner<3, 3>() = r;
  pose.worldToCamera.topRightCorner<3, 1>() = -r * eye;
  return pose;
}

SynthCameraPose mainCameraPose(float distanceM, float heightM, float targetHeightM) {
  return lookAt(Vec3f(0, heightM, distanceM), Vec3f(0, targetHeightM, 0));
}

SynthCameraPose backCameraPose(float distanceM, float heightM, float targetHeightM) {
  return lookAt(Vec3f(0, heightM, -distanceM), Vec3f(0, targetHeightM, 0));
}

Eigen::Matrix4f mainFromCamera(const SynthCameraPose& main, const SynthCameraPose& camera) {
  return main.worldToCamera * camera.cameraToWorld();
}

// ---------------------------------------------------------------------------------------
// Environment

TriMesh makeRectangle(const Vec3f& centre, const Vec3f& axisU, const Vec3f& axisV, float halfU,
                      float halfV, int n) {
  if (n < 1) throw std::invalid_argument("makeRectangle: n must be >= 1");
  TriMesh m;
  const Vec3f u = axisU.normalized(), v = axisV.normalized();
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const float a = 2.0f * float(i) / float(n) - 1.0f, b = 2.0f * float(j) / float(n) - 1.0f;
      m.vertices.push_back(centre + a * halfU * u + b * halfV * v);
    }
  }
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      m.faces.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.faces.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  }
  m.normals.assign(m.vertices.size(), u.cross(v).normalized());
  return m;
}

TriMesh makeFloor(float halfWidthM, float halfDepthM, int n) {
  // z x x = +y
  return makeRectangle(Vec3f::Zero(), Vec3f::UnitZ(), Vec3f::UnitX(), halfDepthM, halfWidthM, n);
}

TriMesh makeWall(float zM, float halfWidthM, float heightM, bool facePlusZ, int n) {
  const Vec3f c(0, 0.5f * heightM, zM);
  // x x y = +z, y x x = -z
  return facePlusZ
             ? makeRectangle(c, Vec3f::UnitX(), Vec3f::UnitY(), halfWidthM, 0.5f * heightM, n)
             : makeRectangle(c, Vec3f::UnitY(), Vec3f::UnitX(), 0.5f * heightM, halfWidthM, n);
}

SynthEnvironmentMeshes makeEnvironment(const SynthEnvironment& spec) {
  if (!(spec.floorHalfWidthM > 0) || !(spec.floorHalfDepthM > 0) || !(spec.wallDistanceM > 0) ||
      !(spec.wallHalfWidthM > 0) || !(spec.wallHeightM > 0) || !(spec.floorCheckerM > 0) ||
      !(spec.wallCheckerM > 0))
    throw std::invalid_argument("makeEnvironment: sizes and checker periods must be positive");
  SynthEnvironmentMeshes env;
  env.spec = spec;
  env.floor = makeFloor(spec.floorHalfWidthM, spec.floorHalfDepthM);
  env.wall = makeWall(-spec.wallDistanceM, spec.wallHalfWidthM, spec.wallHeightM, true);
  if (spec.rearWallDistanceM > 0)
    env.rearWall = makeWall(spec.rearWallDistanceM, spec.wallHalfWidthM, spec.wallHeightM, false);
  return env;
}

std::vector<SynthSurface> SynthEnvironmentMeshes::surfaces() const {
  std::vector<SynthSurface> out;
  auto add = [&](const TriMesh& mesh, const Vec3f& albedo, float period, float contrast) {
    SynthSurface s;
    s.mesh = &mesh;
    s.label = 0;
    s.albedo = albedo;
    s.pattern = SynthPattern::kChecker;
    s.patternPeriodM = period;
    s.patternContrast = contrast;
    s.backFaceCulling = true;
    s.normals = SynthNormals::kFlat;
    out.push_back(s);
  };
  add(floor, spec.floorAlbedo, spec.floorCheckerM, spec.floorContrast);
  add(wall, spec.wallAlbedo, spec.wallCheckerM, spec.wallContrast);
  if (!rearWall.faces.empty()) add(rearWall, spec.wallAlbedo, spec.wallCheckerM, spec.wallContrast);
  return out;
}

// ---------------------------------------------------------------------------------------
// Rendering

SynthView renderSynthView(const PinholeCamera& camera, const Eigen::Matrix4f& worldToCamera,
                          const std::vector<SynthSurface>& surfaces,
                          const SynthLighting& lighting) {
  require(!*camera.problem(), camera.problem());
  require(worldToCamera.allFinite(), "the pose is not finite");
  require((worldToCamera.row(3) - Eigen::RowVector4f(0, 0, 0, 1)).cwiseAbs().maxCoeff() <= 1e-6f,
          "the pose's bottom row is not (0, 0, 0, 1)");
  const Eigen::Matrix3f rot = worldToCamera.topLeftCorner<3, 3>();
  require((rot.transpose() * rot - Eigen::Matrix3f::Identity()).cwiseAbs().maxCoeff() <= 1e-4f &&
              rot.determinant() > 0,
          "the pose's rotation is not orthonormal with determinant +1");
  require(lighting.towardLight.allFinite() && lighting.towardLight.norm() > 0,
          "lighting.towardLight must be a finite non-zero vector");
  require(lighting.intensity >= 0 && lighting.ambient >= 0 && std::isfinite(lighting.intensity) &&
              std::isfinite(lighting.ambient),
          "lighting.intensity and lighting.ambient must be finite and >= 0");

  std::vector<PreparedSurface> prepared(surfaces.size());
  for (std::size_t k = 0; k < surfaces.size(); ++k) {
    const SynthSurface& s = surfaces[k];
    const std::string name = "surface " + std::to_string(k) + ": ";
    require(s.mesh != nullptr, name + "mesh is null");
    const std::string meshProblem = validateMesh(*s.mesh);
    require(meshProblem.empty(), name + meshProblem);
    require(s.label <= 3, name + "label " + std::to_string(s.label) + " is not 0..3");
    require(inUnit(s.albedo.x()) && inUnit(s.albedo.y()) && inUnit(s.albedo.z()),
            name + "albedo is not in [0, 1]");
    require(inUnit(s.patternContrast), name + "patternContrast is not in [0, 1]");
    require(s.patternPeriodM > 0 && std::isfinite(s.patternPeriodM),
            name + "patternPeriodM must be positive");
    require(s.patternPoints == nullptr || s.patternPoints->size() == s.mesh->vertices.size(),
            name + "patternPoints must have one point per vertex");
    PreparedSurface& ps = prepared[k];
    ps.surface = &s;
    if (s.pattern == SynthPattern::kStripes && s.patternContrast > 0) {
      require(s.patternAxis.allFinite() && s.patternAxis.norm() > 0,
              name + "patternAxis must be a finite non-zero vector");
      ps.axis = s.patternAxis.normalized();
    }
    if (s.normals == SynthNormals::kSmooth) {
      if (s.mesh->hasNormals()) {
        ps.normals = &s.mesh->normals;
      } else {
        ps.computedNormals = vertexNormals(*s.mesh);
        ps.normals = &ps.computedNormals;
      }
    }
  }

  // 1. One z-buffer, layer = surface index, culling per surface.
  Rasterizer rasterizer(camera);
  for (std::size_t k = 0; k < surfaces.size(); ++k) {
    RasterOptions options = rasterizer.options();
    options.cull_back_faces = surfaces[k].backFaceCulling;
    rasterizer.setOptions(options);
    rasterizer.draw(*surfaces[k].mesh, worldToCamera, static_cast<int>(k));
  }
  const RasterBuffers& buf = rasterizer.buffers();

  SynthView view;
  const int w = camera.width, h = camera.height;
  view.depthM = buf.depthMat();
  view.ids = buf.layerIdMat();
  view.faces = buf.faceIdMat();
  view.normals = cv::Mat(h, w, CV_32FC3, cv::Scalar::all(0));
  view.labels = cv::Mat(h, w, CV_8UC1, cv::Scalar(0));
  view.color = cv::Mat(h, w, CV_8UC3, cv::Scalar::all(0));

  const Vec3f trans = worldToCamera.topRightCorner<3, 1>();
  const Vec3f light = lighting.towardLight.normalized();

  // 2.-4. Per pixel, independent of every other pixel (deterministic for any thread count).
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int v = rows.begin(); v < rows.end(); ++v) {
      auto* normalRow = view.normals.ptr<cv::Vec3f>(v);
      auto* labelRow = view.labels.ptr<std::uint8_t>(v);
      auto* colorRow = view.color.ptr<cv::Vec3b>(v);
      for (int u = 0; u < w; ++u) {
        const std::size_t i = buf.index(u, v);
        const std::int32_t layer = buf.layer_id[i];
        if (layer < 0) continue;
        const PreparedSurface& ps = prepared[layer];
        const SynthSurface& s = *ps.surface;
        const TriMesh& mesh = *s.mesh;
        const Vec3i& f = mesh.faces[buf.face_id[i]];
        const Eigen::Vector3f& b = buf.bary[i];
        const Vec3f& x0 = mesh.vertices[f[0]];
        const Vec3f& x1 = mesh.vertices[f[1]];
        const Vec3f& x2 = mesh.vertices[f[2]];
        const Vec3f p = b[0] * x0 + b[1] * x1 + b[2] * x2;
        const Vec3f pCam = rot * p + trans;  // also the viewing ray from the camera centre

        // Geometric normal, flipped to the seen side (only ever needed for double-sided
        // surfaces: a drawn face of a culled surface faces the camera already).
        Vec3f ng = (x1 - x0).cross(x2 - x0);
        const float ngLen = ng.norm();
        ng = ngLen > 0 ? Vec3f(ng / ngLen) : Vec3f(-rot.transpose() * pCam.normalized());
        const float side = (rot * ng).dot(pCam) > 0 ? -1.0f : 1.0f;
        Vec3f n = side * ng;
        if (ps.normals) {
          const std::vector<Vec3f>& vn = *ps.normals;
          const Vec3f ns = b[0] * vn[f[0]] + b[1] * vn[f[1]] + b[2] * vn[f[2]];
          const float nsLen = ns.norm();
          if (nsLen > 1e-12f) n = side * ns / nsLen;
        }
        const Vec3f nCam = (rot * n).normalized();
        normalRow[u] = cv::Vec3f(nCam.x(), nCam.y(), nCam.z());
        labelRow[u] = s.label;

        Vec3f q = p;
        if (s.patternPoints) {
          const std::vector<Vec3f>& pp = *s.patternPoints;
          q = b[0] * pp[f[0]] + b[1] * pp[f[1]] + b[2] * pp[f[2]];
        }
        const float shade = lighting.ambient + lighting.intensity * std::max(0.0f, n.dot(light));
        const Vec3f c = (patternFactor(ps, q) * shade) * s.albedo;
        colorRow[u] = cv::Vec3b(to8(c.z()), to8(c.y()), to8(c.x()));  // BGR
      }
    }
  });
  return view;
}

SynthFrame makeSensorFrame(const SynthView& view, const PinholeCamera& camera,
                           const SensorParams& params, std::uint64_t seed, std::int64_t frame) {
  SensorInput input;
  input.depth_m = view.depthM;
  input.normals = view.normals;
  input.ids = view.ids;
  SensorDepthFrame depth = simulateSensorDepth(input, camera, params, seed, frame);
  SynthFrame out;
  out.depth = depth.depth_raw;
  out.flags = depth.flags;
  out.color = simulateSensorColor(view.color, params, seed, frame);
  return out;
}

}  // namespace simulcap
