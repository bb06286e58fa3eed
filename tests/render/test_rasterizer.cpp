// CPU z-buffer rasterizer: analytic depth of a sphere and of a tilted plane, perspective-
// correct barycentrics, exact coverage (top-left rule), near-plane clipping, layers,
// world-to-camera poses and buffer reuse.

#include "camera/PointCloud.h"
#include "mesh/TriMesh.h"
#include "render/Rasterizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

namespace simulcap {
namespace {

PinholeCamera testCamera() {
  PinholeCamera cam;
  cam.width = 160, cam.height = 120, cam.fx = 150.0, cam.fy = 140.0, cam.cx = 79.5, cam.cy = 59.5;
  return cam;
}

Eigen::Vector3f pixelRay(const PinholeCamera& cam, int u, int v) {
  return {float((u - cam.cx) / cam.fx), float((v - cam.cy) / cam.fy), 1.0f};
}

/// Vertices are snapped to 1/256 px, which shifts the rasterised triangle sideways by up
/// to sqrt(2) / 512 px: the point reconstructed from the barycentrics may sit that far
/// (z sqrt(2) / (512 f) metres) from the pixel's ray. Tolerance: twice that.
float snapTolerance(const PinholeCamera& cam, float z) {
  return 2.0f * z * 1.4143f / (512.0f * float(std::min(cam.fx, cam.fy)));
}

/// The point of pixel i reconstructed from its face and barycentrics.
Eigen::Vector3f baryPoint(const RasterBuffers& buf, const TriMesh& mesh, std::size_t i) {
  const Vec3i& f = mesh.faces[buf.face_id[i]];
  const Eigen::Vector3f& b = buf.bary[i];
  return b[0] * mesh.vertices[f[0]] + b[1] * mesh.vertices[f[1]] + b[2] * mesh.vertices[f[2]];
}

TriMesh quadMesh(const Vec3f& a, const Vec3f& b, const Vec3f& c, const Vec3f& d) {
  TriMesh m;
  m.vertices = {a, b, c, d};
  m.faces = {Vec3i(0, 1, 2), Vec3i(0, 2, 3)};
  return m;
}

TEST(Rasterizer, SphereMatchesAnalyticDepth) {
  const PinholeCamera cam = testCamera();
  const Vec3f c(0.05f, -0.03f, 1.5f);
  const float r = 0.4f;
  const int rings = 64, segments = 128;
  const TriMesh sphere = makeUvSphere(c, r, rings, segments);
  Rasterizer rasterizer(cam);
  const RasterBuffers& buf = rasterizer.render(sphere);

  // The mesh is inscribed: each face is a plane at distance r cos(rho) from the centre,
  // rho the angular circumradius of the face, at most half the diagonal of a UV cell:
  // rho <= sqrt(dtheta^2 + dphi^2) / 2. So the mesh lies between the spheres of radius
  // r cos(rho) and r, and along a ray hitting the sphere at incidence gamma the depth
  // exceeds the analytic one by at most ~ r (1 - cos rho) / cos(gamma) (first order).
  const double pi = 3.14159265358979323846;
  const double rho = 0.5 * std::hypot(pi / rings, 2 * pi / segments);
  const float gap = float(r * (1 - std::cos(rho)));  // 2.4e-4 m here
  const float snap = 1e-4f;  // vertices snapped to 1/256 px, float depth: << this
  int checked = 0;
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const std::size_t i = buf.index(u, v);
      const Eigen::Vector3f d = pixelRay(cam, u, v);
      // Ray X = t d (z = t): |t d - c|^2 = R^2.
      auto hit = [&](float radius, float& t) {
        const float bq = d.dot(c), aq = d.squaredNorm(), cq = c.squaredNorm() - radius * radius;
        const float disc = bq * bq - aq * cq;
        if (disc < 0) return false;
        t = (bq - std::sqrt(disc)) / aq;
        return true;
      };
      float t_outer = 0, t_inner = 0;
      const bool outer = hit(r + 1e-4f, t_outer),
                 inner = hit(float(r * std::cos(rho)) - 1e-4f, t_inner);
      if (buf.face_id[i] >= 0) {
        EXPECT_TRUE(outer) << "pixel " << u << "," << v << " drawn outside the sphere";
      } else {
        EXPECT_FALSE(inner) << "pixel " << u << "," << v << " missing inside the sphere";
      }
      float t = 0;
      if (buf.face_id[i] < 0 || !hit(r, t)) continue;
      const Eigen::Vector3f normal = (t * d - c) / r;
      const float cos_gamma = -normal.dot(d.normalized());
      if (cos_gamma < 0.5f) continue;  // grazing rays near the silhouette
      const float err = buf.depth[i] - t;
      EXPECT_GT(err, -snap) << "pixel " << u << "," << v << " in front of the sphere";
      EXPECT_LT(err, gap / cos_gamma + snap) << "pixel " << u << "," << v;
      ++checked;
    }
  }
  EXPECT_GT(checked, 3000);
}

TEST(Rasterizer, TiltedPlaneDepthAndPerspectiveCorrectBarycentrics) {
  const PinholeCamera cam = testCamera();
  const Vec3f n = Vec3f(0.3f, -0.2f, -1.0f).normalized();
  const Vec3f c(0.1f, -0.05f, 1.5f);
  const TriMesh plane = makeQuad(c, n, 1.2f, 3);
  Rasterizer rasterizer(cam);
  const RasterBuffers& buf = rasterizer.render(plane);
  int covered = 0;
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const std::size_t i = buf.index(u, v);
      if (buf.face_id[i] < 0) {
        EXPECT_EQ(buf.depth[i], 0.0f);
        EXPECT_EQ(buf.layer_id[i], -1);
        continue;
      }
      ++covered;
      const float z = n.dot(c) / n.dot(pixelRay(cam, u, v));  // ray-plane intersection
      EXPECT_NEAR(buf.depth[i], z, 1e-4f) << u << "," << v;
      EXPECT_EQ(buf.layer_id[i], 0);
      // Perspective-correct barycentrics reproduce the pixel's 3D point on its face.
      const Eigen::Vector3f& b = buf.bary[i];
      EXPECT_NEAR(b.sum(), 1.0f, 1e-5f);
      EXPECT_GT(b.minCoeff(), -1e-4f);
      const Eigen::Vector3f p = cam.backProject(float(u), float(v), buf.depth[i]);
      EXPECT_LT((baryPoint(buf, plane, i) - p).norm(), snapTolerance(cam, z)) << u << "," << v;
    }
  }
  EXPECT_GT(covered, 3000);
}

/// Axis-aligned square in the plane z = 2 whose corners project onto pixel centres
/// (u0, v0) and (u1, v1). cam: fx = fy = 100, cx = cy = 32.
TriMesh pixelSquare(int u0, int v0, int u1, int v1, bool facing_camera) {
  auto at = [](int u, int v) { return Vec3f((u - 32) * 0.02f, (v - 32) * 0.02f, 2.0f); };
  TriMesh m = quadMesh(at(u0, v0), at(u0, v1), at(u1, v1), at(u1, v0));  // front: ccw from -z
  if (!facing_camera) {
    for (Vec3i& f : m.faces) std::swap(f[1], f[2]);
  }
  return m;
}

PinholeCamera squareCamera() {
  PinholeCamera cam;
  cam.width = 64, cam.height = 64, cam.fx = cam.fy = 100.0, cam.cx = cam.cy = 32.0;
  return cam;
}

/// Renders every face of @p mesh on its own and counts how often each pixel is drawn.
std::vector<int> drawCounts(const PinholeCamera& cam, const TriMesh& mesh,
                            const RasterOptions& opt = {}) {
  Rasterizer rasterizer(cam, opt);
  std::vector<int> count(std::size_t(cam.width) * cam.height, 0);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    rasterizer.clear();
    rasterizer.draw(mesh.vertices, {mesh.faces[f]}, 0);
    for (std::size_t i = 0; i < count.size(); ++i) count[i] += rasterizer.buffers().face_id[i] >= 0;
  }
  return count;
}

TEST(Rasterizer, SharedEdgesDrawEveryPixelExactlyOnce) {
  const PinholeCamera cam = squareCamera();
  // Wide, square and tall rectangles (rows and columns are scanned differently), both
  // windings. Corners and the diagonal run through pixel centres: the top-left rule keeps
  // the top row and the left column, drops the bottom row and the right column.
  const int rects[3][4] = {{2, 20, 62, 29}, {10, 20, 50, 60}, {30, 1, 37, 63}};
  for (const auto& r : rects) {
    for (bool front : {true, false}) {
      const std::vector<int> count = drawCounts(cam, pixelSquare(r[0], r[1], r[2], r[3], front));
      int total = 0;
      for (int v = 0; v < cam.height; ++v) {
        for (int u = 0; u < cam.width; ++u) {
          const int expected = (u >= r[0] && u < r[2] && v >= r[1] && v < r[3]) ? 1 : 0;
          EXPECT_EQ(count[v * cam.width + u], expected) << u << "," << v << " front " << front;
          total += count[v * cam.width + u];
        }
      }
      EXPECT_EQ(total, (r[2] - r[0]) * (r[3] - r[1]));
    }
  }
}

TEST(Rasterizer, JitteredGridIsWatertight) {
  // A 6x6 grid of cells over pixel centres 8..56 with jittered interior vertices: every
  // pixel centre of the covered square belongs to exactly one of the 72 triangles.
  const PinholeCamera cam = squareCamera();
  TriMesh grid;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> jitter(-2.7f, 2.7f);
  const int n = 6;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      float u = 8.0f + 8.0f * i, v = 8.0f + 8.0f * j;
      if (i > 0 && i < n && j > 0 && j < n) u += jitter(rng), v += jitter(rng);
      grid.vertices.emplace_back((u - 32) * 0.02f, (v - 32) * 0.02f, 2.0f);
    }
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      grid.faces.emplace_back(a, d, c);
      grid.faces.emplace_back(a, c, b);
    }
  }
  const std::vector<int> count = drawCounts(cam, grid);
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const int expected = (u >= 8 && u < 56 && v >= 8 && v < 56) ? 1 : 0;
      EXPECT_EQ(count[v * cam.width + u], expected) << u << "," << v;
    }
  }
}

TEST(Rasterizer, FaceIdsAreTheFacesThatContainThePixel) {
  const PinholeCamera cam = squareCamera();
  const TriMesh square = pixelSquare(10, 20, 50, 60, true);
  Rasterizer rasterizer(cam);
  const RasterBuffers& buf = rasterizer.render(square);
  // Face 0 = (a, b, c) covers the lower-left half (v - 20 > u - 10), face 1 the rest.
  for (int v = 20; v < 60; ++v) {
    for (int u = 10; u < 50; ++u) {
      const std::size_t i = buf.index(u, v);
      if (v - 20 == u - 10) continue;  // the diagonal: either, by the fill rule
      EXPECT_EQ(buf.face_id[i], (v - 20 > u - 10) ? 0 : 1) << u << "," << v;
      EXPECT_NEAR(buf.depth[i], 2.0f, 1e-6f);
    }
  }
}

TEST(Rasterizer, BackFaceCulling) {
  const PinholeCamera cam = squareCamera();
  RasterOptions cull;
  cull.cull_back_faces = true;
  Rasterizer culled(cam, cull), plain(cam);
  const TriMesh away = pixelSquare(10, 20, 50, 60, false);
  EXPECT_EQ(std::count(culled.render(away).face_id.begin(), culled.buffers().face_id.end(), -1),
            cam.width * cam.height);
  EXPECT_EQ(std::count(plain.render(away).face_id.begin(), plain.buffers().face_id.end(), -1),
            cam.width * cam.height - 1600);
  // A closed convex mesh looks the same with and without culling (each pixel is covered by
  // one front and one back face, and the front one is nearer).
  const PinholeCamera tc = testCamera();
  const TriMesh sphere = makeUvSphere(Vec3f(0, 0, 1.2f), 0.5f, 24, 48);
  Rasterizer a(tc, cull), b(tc);
  a.render(sphere);
  b.render(sphere);
  EXPECT_EQ(a.buffers().depth, b.buffers().depth);
  EXPECT_EQ(a.buffers().face_id, b.buffers().face_id);
}

TEST(Rasterizer, NearPlaneClipsTriangles) {
  const PinholeCamera cam = testCamera();
  // The plane z = 1 - 0.75 y spans z from 2.5 (top) to -0.5 (bottom), crossing the
  // near plane z = 1 along the image's middle row band.
  const TriMesh plane =
      quadMesh(Vec3f(-3, -2, 2.5f), Vec3f(-3, 2, -0.5f), Vec3f(3, 2, -0.5f), Vec3f(3, -2, 2.5f));
  RasterOptions opt;
  opt.near_m = 1.0f;
  Rasterizer rasterizer(cam, opt);
  const RasterBuffers& buf = rasterizer.render(plane);
  int near_side = 0, far_side = 0;
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const std::size_t i = buf.index(u, v);
      const Eigen::Vector3f d = pixelRay(cam, u, v);
      const float z = 1.0f / (1.0f + 0.75f * d.y());  // ray-plane intersection
      if (z < 1.0f - 1e-3f) {
        EXPECT_EQ(buf.face_id[i], -1) << u << "," << v << " nearer than the near plane";
        ++near_side;
      } else if (z > 1.0f + 1e-3f) {
        ASSERT_GE(buf.face_id[i], 0) << u << "," << v;
        EXPECT_NEAR(buf.depth[i], z, 1e-4f);
        // The clipped sub-triangles' barycentrics still refer to the original face.
        EXPECT_LT(
            (baryPoint(buf, plane, i) - cam.backProject(float(u), float(v), buf.depth[i])).norm(),
            snapTolerance(cam, z));
        ++far_side;
      }
    }
  }
  EXPECT_GT(near_side, 1000);
  EXPECT_GT(far_side, 1000);
  // Clipping keeps the mesh watertight: no pixel drawn twice.
  const std::vector<int> count = drawCounts(cam, plane, opt);
  EXPECT_LE(*std::max_element(count.begin(), count.end()), 1);
}

TEST(Rasterizer, LayersShareOneZBuffer) {
  const PinholeCamera cam = testCamera();
  const TriMesh back = makeQuad(Vec3f(0, 0, 3.0f), Vec3f(0, 0, -1), 10.0f, 2);  // fills the view
  const TriMesh ball = makeUvSphere(Vec3f(0, 0, 2.0f), 0.4f, 16, 32);
  Rasterizer a(cam), b(cam);
  a.render({&back, &ball});
  b.clear();
  b.draw(ball, 1);  // the other draw order gives the same picture
  b.draw(back, 0);
  int ball_pixels = 0;
  for (std::size_t i = 0; i < a.buffers().depth.size(); ++i) {
    ASSERT_GE(a.buffers().layer_id[i], 0);
    const bool on_ball = a.buffers().depth[i] < 2.5f;
    EXPECT_EQ(a.buffers().layer_id[i], on_ball ? 1 : 0);
    ball_pixels += on_ball;
  }
  EXPECT_GT(ball_pixels, 1000);
  EXPECT_EQ(a.buffers().depth, b.buffers().depth);
  EXPECT_EQ(a.buffers().layer_id, b.buffers().layer_id);
  EXPECT_EQ(a.buffers().face_id, b.buffers().face_id);
}

TEST(Rasterizer, WorldToCameraPose) {
  const PinholeCamera cam = testCamera();
  // Rotation by 90 degrees about z and a dyadic translation: exact in float, so the
  // posed render must equal the render of the pre-transformed mesh bit for bit.
  Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
  T.topLeftCorner<3, 3>() << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  T.topRightCorner<3, 1>() << 0.125f, -0.25f, 1.5f;
  const TriMesh world = makeUvSphere(Vec3f(0.25f, 0.125f, 0.5f), 0.5f, 20, 40);
  TriMesh in_camera = world;
  for (Vec3f& p : in_camera.vertices) p = T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
  Rasterizer a(cam), b(cam);
  a.render({&world}, T);
  b.render(in_camera);
  EXPECT_EQ(a.buffers().depth, b.buffers().depth);
  EXPECT_EQ(a.buffers().face_id, b.buffers().face_id);
}

TEST(Rasterizer, ReusedBuffersEqualAFreshRender) {
  const PinholeCamera cam = testCamera();
  const TriMesh big = makeUvSphere(Vec3f(0, 0, 1.0f), 0.6f, 24, 48);
  const TriMesh small = makeQuad(Vec3f(0.1f, 0.1f, 2.0f), Vec3f(0.2f, 0.1f, -1.0f), 0.3f, 2);
  Rasterizer reused(cam), fresh(cam);
  reused.render(big);
  reused.render(small);
  fresh.render(small);
  EXPECT_EQ(reused.buffers().depth, fresh.buffers().depth);
  EXPECT_EQ(reused.buffers().face_id, fresh.buffers().face_id);
  EXPECT_EQ(reused.buffers().layer_id, fresh.buffers().layer_id);
  EXPECT_EQ(reused.buffers().bary, fresh.buffers().bary);
  const cv::Mat depth = reused.buffers().depthMat();
  ASSERT_EQ(depth.type(), CV_32FC1);
  EXPECT_EQ(depth.at<float>(7, 5), reused.buffers().depth[reused.buffers().index(5, 7)]);
}

TEST(Rasterizer, PointCloudOfRenderedPlaneHasThePlaneNormal) {
  const PinholeCamera cam = testCamera();
  const Vec3f n = Vec3f(-0.25f, 0.35f, -1.0f).normalized();
  const Vec3f c(0.0f, 0.05f, 1.8f);
  Rasterizer rasterizer(cam);
  const cv::Mat depth = rasterizer.render(makeQuad(c, n, 1.5f, 4)).depthMat();
  const PointCloud cloud = depthToPointCloud(depth, cam, DepthParams{});
  ASSERT_GT(cloud.size(), 5000u);
  for (std::size_t k = 0; k < cloud.size(); ++k) {
    EXPECT_NEAR(n.dot(cloud.points[k] - c), 0.0f, 1e-4f);
    EXPECT_GT(cloud.normals[k].dot(n), 0.9999f) << cloud.pixels[k];
  }
  const cv::Mat preview = normalPreview(depth, cam, DepthParams{});
  EXPECT_EQ(preview.type(), CV_8UC3);
}

}  // namespace
}  // namespace simulcap
