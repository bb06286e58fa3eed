// Visibility split against the scene's z-buffer: a sphere's camera-facing half (with a
// world-to-camera pose too), occluders hiding part or all of a target, a garment layer over
// a body, the depth tolerance, points outside the image, mask helpers, bad input.

#include "eval/Visibility.h"
#include "mesh/TriMesh.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <cmath>
#include <stdexcept>

namespace simulcap {
namespace {

PinholeCamera testCamera() {
  PinholeCamera cam;
  cam.width = 320, cam.height = 240, cam.fx = 300, cam.fy = 300, cam.cx = 159.5, cam.cy = 119.5;
  return cam;
}

/// cos of the angle between the outward normal of sphere point p and the direction to the
/// eye: > 0 faces the camera (seen, for a lone convex sphere), < 0 faces away.
float facing(const Vec3f& p, const Vec3f& centre, const Vec3f& eye) {
  return (p - centre).normalized().dot((eye - p).normalized());
}

int count(const std::vector<std::uint8_t>& mask) {
  int n = 0;
  for (std::uint8_t m : mask) n += m != 0;
  return n;
}

/// Checks @p mask against the analytic split of a lone sphere (camera frame: centre @p c,
/// radius @p r, vertices @p cam_vertices): a vertex facing the camera is seen, one facing
/// away is not. Within @p band_px pixels of the sphere's silhouette (the projected angle
/// between the vertex's ray and the silhouette cone, f (alpha - beta)) the nearest pixel
/// may show the surface beside the vertex, so either answer passes there; the band also
/// bounds the difference of the visible count from the analytic one. Returns the number
/// of vertices in the band.
int expectFacingSplit(const std::vector<Vec3f>& cam_vertices, const Vec3f& c, float r,
                      const std::vector<std::uint8_t>& mask, float band_px) {
  EXPECT_EQ(mask.size(), cam_vertices.size());
  const float f = float(testCamera().fx);
  const float alpha = std::asin(r / c.norm());  // half-angle of the silhouette cone
  int in_band = 0, facing_count = 0, mismatches = 0;
  for (std::size_t i = 0; i < cam_vertices.size(); ++i) {
    const Vec3f& p = cam_vertices[i];
    const bool faces = facing(p, c, Vec3f::Zero()) > 0;
    facing_count += faces;
    mismatches += faces != (mask[i] != 0);
    const float beta = std::acos(std::min(1.0f, p.normalized().dot(c.normalized())));
    if (f * (alpha - beta) < band_px) {
      ++in_band;
    } else {
      EXPECT_EQ(mask[i], faces ? 1 : 0) << "vertex " << i << " at " << f * (alpha - beta)
                                        << " px from the silhouette, facing " << faces;
    }
  }
  EXPECT_LE(mismatches, in_band / 2);  // only part of the band is wrong (measured: ~1/5)
  EXPECT_NEAR(count(mask), facing_count, mismatches);
  return in_band;
}

TEST(Visibility, SphereShowsTheHalfFacingTheCamera) {
  const Vec3f c(0.05f, -0.02f, 2.0f);
  const TriMesh sphere = makeUvSphere(c, 0.3f, 40, 80);
  const std::vector<std::uint8_t> mask = visibleVertices(testCamera(), {&sphere}, 0);
  // One pixel around the silhouette: seen almost edge-on, it holds ~14% of the vertices.
  const int in_band = expectFacingSplit(sphere.vertices, c, 0.3f, mask, 1.0f);
  EXPECT_LT(in_band, int(sphere.vertices.size()) * 15 / 100);
  // The seen cap is a bit less than a hemisphere (seen from 2 m): about 46% of the area.
  EXPECT_GT(count(mask), int(sphere.vertices.size()) * 35 / 100);
  EXPECT_LT(count(mask), int(sphere.vertices.size()) * 60 / 100);
}

TEST(Visibility, WorldToCameraPoseIsApplied) {
  // Camera at world (0, 0.1, 0) looking along world +x: p_cam = R (p - eye), R's rows the
  // camera axes in world coordinates (x_cam = world y, y_cam = world z, z_cam = world x).
  Eigen::Matrix3f r;
  r << 0, 1, 0, 0, 0, 1, 1, 0, 0;
  const Vec3f eye(0, 0.1f, 0);
  Eigen::Matrix4f world_to_camera = Eigen::Matrix4f::Identity();
  world_to_camera.topLeftCorner<3, 3>() = r;
  world_to_camera.topRightCorner<3, 1>() = -r * eye;
  const Vec3f c(2.0f, 0.0f, 0.05f);
  const TriMesh sphere = makeUvSphere(c, 0.3f, 40, 80);
  const std::vector<std::uint8_t> mask =
      visibleVertices(testCamera(), {&sphere}, 0, world_to_camera);
  std::vector<Vec3f> cam_vertices;
  for (const Vec3f& p : sphere.vertices) cam_vertices.push_back(r * (p - eye));
  expectFacingSplit(cam_vertices, r * (c - eye), 0.3f, mask, 1.0f);
  // Without the pose the sphere (at z = 0.05 m, off to the side) is out of view.
  EXPECT_EQ(count(visibleVertices(testCamera(), {&sphere}, 0)), 0);
}

TEST(Visibility, OccluderHidesTheTarget) {
  const Vec3f c(0, 0, 2.0f);
  const TriMesh sphere = makeUvSphere(c, 0.3f, 40, 80);
  // A board at z = 1.2 covering every ray with x < 0 (the left half of the view).
  TriMesh board;
  board.vertices = {Vec3f(-2, -2, 1.2f), Vec3f(0, -2, 1.2f), Vec3f(0, 2, 1.2f), Vec3f(-2, 2, 1.2f)};
  board.faces = {Vec3i(0, 1, 2), Vec3i(0, 2, 3)};
  const std::vector<std::uint8_t> mask = visibleVertices(testCamera(), {&board, &sphere}, 1);
  const float f = float(testCamera().fx);
  const float alpha = std::asin(0.3f / c.norm());
  int front_right = 0;
  for (std::size_t i = 0; i < sphere.vertices.size(); ++i) {
    const Vec3f& p = sphere.vertices[i];
    const float rim_px =
        f * (alpha - std::acos(std::min(1.0f, p.normalized().dot(c.normalized()))));
    const float edge_px = f * p.x() / p.z();  // projected distance right of the board's edge
    if (edge_px < -1.0f) {
      EXPECT_EQ(mask[i], 0) << "behind the board: " << p.transpose();
    } else if (edge_px > 1.0f && rim_px > 1.0f) {
      const bool faces = facing(p, c, Vec3f::Zero()) > 0;
      EXPECT_EQ(mask[i], faces ? 1 : 0) << "in the open: " << p.transpose();
      front_right += faces;
    }
  }
  EXPECT_GT(front_right, 300);
  // The board itself is in front of everything: its points in view are all visible (its
  // corners lie outside the image, so they are not).
  const std::vector<Vec3f> on_board = {Vec3f(-0.3f, 0.1f, 1.2f), Vec3f(-0.05f, -0.2f, 1.2f),
                                       Vec3f(-2, -2, 1.2f)};
  EXPECT_EQ(visiblePoints(testCamera(), {&board, &sphere}, on_board, Eigen::Matrix4f::Identity()),
            (std::vector<std::uint8_t>{1, 1, 0}));

  // A wall in front of the whole view hides every vertex; behind the sphere it hides none.
  const TriMesh wall = makeQuad(Vec3f(0, 0, 1.0f), -Vec3f::UnitZ(), 10.0f, 2);
  EXPECT_EQ(count(visibleVertices(testCamera(), {&sphere, &wall}, 0)), 0);
  const TriMesh back_wall = makeQuad(Vec3f(0, 0, 3.0f), -Vec3f::UnitZ(), 10.0f, 2);
  EXPECT_EQ(visibleVertices(testCamera(), {&sphere, &back_wall}, 0),
            visibleVertices(testCamera(), {&sphere}, 0));
}

TEST(Visibility, GarmentLayerHidesTheBodyUnderIt) {
  const Vec3f c(0, 0, 2.0f);
  const TriMesh body = makeUvSphere(c, 0.30f, 40, 80);
  const TriMesh garment = makeUvSphere(c, 0.32f, 40, 80);  // 2 cm over the body everywhere
  const std::vector<const TriMesh*> scene = {&body, &garment};
  EXPECT_EQ(count(visibleVertices(testCamera(), scene, 0)), 0);
  expectFacingSplit(garment.vertices, c, 0.32f, visibleVertices(testCamera(), scene, 1), 1.0f);
}

TEST(Visibility, DepthToleranceDecides) {
  // A wall at z = 1 over the whole view and points just behind it, in the middle pixel.
  const TriMesh wall = makeQuad(Vec3f(0, 0, 1.0f), -Vec3f::UnitZ(), 10.0f, 2);
  const std::vector<Vec3f> points = {Vec3f(0, 0, 1.004f), Vec3f(0, 0, 1.006f), Vec3f(0, 0, 0.99f),
                                     Vec3f(0.01f, 0.01f, 1.0f)};
  const Eigen::Matrix4f id = Eigen::Matrix4f::Identity();
  VisibilityOptions opt;  // 5 mm
  EXPECT_EQ(visiblePoints(testCamera(), {&wall}, points, id, opt),
            (std::vector<std::uint8_t>{1, 0, 1, 1}));
  opt.depth_tolerance_m = 0.0f;
  opt.relative_tolerance = 0.007f;  // tol = 7 mm at 1 m
  EXPECT_EQ(visiblePoints(testCamera(), {&wall}, points, id, opt),
            (std::vector<std::uint8_t>{1, 1, 1, 1}));
  opt.relative_tolerance = 0.001f;  // 1 mm
  EXPECT_EQ(visiblePoints(testCamera(), {&wall}, points, id, opt),
            (std::vector<std::uint8_t>{0, 0, 1, 1}));
}

TEST(Visibility, PointsOutsideTheViewAreInvisibleAndEmptyPixelsVisible) {
  const TriMesh small = makeQuad(Vec3f(0, 0, 1.0f), -Vec3f::UnitZ(), 0.1f, 1);
  const std::vector<Vec3f> points = {
      Vec3f(0, 0, -1.0f),       // behind the camera
      Vec3f(0, 0, 0.005f),      // nearer than the near plane
      Vec3f(2.0f, 0, 1.0f),     // projects right of the image
      Vec3f(0, -1.0f, 1.0f),    // above the image
      Vec3f(0.3f, 0.2f, 5.0f),  // in view, nothing drawn at its pixel
      Vec3f(0, 0, 2.0f),        // behind the small quad
  };
  EXPECT_EQ(visiblePoints(testCamera(), {&small}, points, Eigen::Matrix4f::Identity()),
            (std::vector<std::uint8_t>{0, 0, 0, 0, 1, 0}));
}

TEST(Visibility, ClassifyAgainstAReusedRasterizer) {
  const TriMesh sphere = makeUvSphere(Vec3f(0, 0, 2.0f), 0.3f, 20, 40);
  Rasterizer rasterizer(testCamera());
  rasterizer.render(std::vector<const TriMesh*>{&sphere});
  const Eigen::Matrix4f id = Eigen::Matrix4f::Identity();
  EXPECT_EQ(classifyVisible(rasterizer, {&sphere}, id, sphere.vertices),
            visibleVertices(testCamera(), {&sphere}, 0));
  EXPECT_THROW(classifyVisible(rasterizer, {&sphere}, id, {Vec3f(std::nanf(""), 0, 1)}),
               std::invalid_argument);
  // A layer that was drawn but not passed.
  EXPECT_THROW(classifyVisible(rasterizer, {}, id, {Vec3f(0, 0, 2.0f)}), std::invalid_argument);
}

TEST(Visibility, MaskHelpers) {
  const std::vector<std::uint8_t> mask = {1, 0, 0, 1, 1, 0};
  const MaskSplit split = splitByMask(mask);
  EXPECT_EQ(split.selected, (std::vector<int>{0, 3, 4}));
  EXPECT_EQ(split.unselected, (std::vector<int>{1, 2, 5}));
  const std::vector<Vec3f> pts = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(2, 0, 0),
                                  Vec3f(3, 0, 0), Vec3f(4, 0, 0), Vec3f(5, 0, 0)};
  EXPECT_EQ(selectPoints(pts, mask), (std::vector<Vec3f>{pts[0], pts[3], pts[4]}));
  EXPECT_EQ(selectPoints(pts, mask, false), (std::vector<Vec3f>{pts[1], pts[2], pts[5]}));
  EXPECT_THROW(selectPoints(pts, {1, 0}), std::invalid_argument);

  // A 2x2-cell grid (9 vertices, 8 faces); keeping the bottom two rows of vertices keeps
  // the 4 faces of the bottom cells and their 6 vertices, colours carried along.
  TriMesh grid = makeQuad(Vec3f::Zero(), Vec3f::UnitZ(), 2.0f, 2);
  for (std::size_t i = 0; i < grid.vertices.size(); ++i) {
    grid.colors.push_back(Rgb8(std::uint8_t(i), 0, 0));
  }
  std::vector<std::uint8_t> keep(9, 0);
  for (int i = 0; i < 6; ++i) keep[i] = 1;
  const TriMesh sub = submeshOfVertices(grid, keep);
  EXPECT_EQ(sub.faceCount(), 4u);
  EXPECT_EQ(sub.vertexCount(), 6u);
  EXPECT_EQ(sub.normals.size(), 6u);
  ASSERT_EQ(sub.colors.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(sub.vertices[i], grid.vertices[i]);
    EXPECT_EQ(sub.colors[i][0], i);
  }
  EXPECT_EQ(validateMesh(sub), "");
  EXPECT_EQ(submeshOfVertices(grid, std::vector<std::uint8_t>(9, 0)).faceCount(), 0u);
  EXPECT_THROW(submeshOfVertices(grid, keep = {1}), std::invalid_argument);
}

TEST(Visibility, BadInputThrows) {
  const TriMesh sphere = makeUvSphere(Vec3f(0, 0, 2.0f), 0.3f, 8, 16);
  const PinholeCamera cam = testCamera();
  EXPECT_THROW(visibleVertices(cam, {&sphere}, 1), std::invalid_argument);
  EXPECT_THROW(visibleVertices(cam, {}, 0), std::invalid_argument);
  EXPECT_THROW(visibleVertices(cam, {&sphere, nullptr}, 0), std::invalid_argument);
  PinholeCamera bad = cam;
  bad.fx = 0;
  EXPECT_THROW(visibleVertices(bad, {&sphere}, 0), std::invalid_argument);
  TriMesh broken = sphere;
  broken.faces[0][0] = -1;
  EXPECT_THROW(visibleVertices(cam, {&sphere, &broken}, 0), std::invalid_argument);
  Eigen::Matrix4f projective = Eigen::Matrix4f::Identity();
  projective(3, 2) = 1;
  EXPECT_THROW(visibleVertices(cam, {&sphere}, 0, projective), std::invalid_argument);
  EXPECT_THROW(
      visiblePoints(cam, {&sphere}, {Vec3f(0, 0, std::nanf(""))}, Eigen::Matrix4f::Identity()),
      std::invalid_argument);
}

}  // namespace
}  // namespace simulcap
