// The dressed envelope (libcore/volume/Envelope.h): a sphere "body" with a sheet "garment"
// 3 cm in front of it gives one closed surface that holds the sphere and the sheet's
// 4 mm shell.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "eval/PointToMesh.h"
#include "mesh/TriMesh.h"
#include "volume/Envelope.h"

namespace simulcap {
namespace {

double signedVolume(const TriMesh& m) {
  double v = 0;
  for (const Vec3i& f : m.faces) {
    v += m.vertices[f[0]].cast<double>().dot(m.vertices[f[1]].cast<double>().cross(m.vertices[f[2]].cast<double>()));
  }
  return v / 6.0;
}

TEST(DressedEnvelope, HoldsTheBodyAndTheGarmentShell) {
  const TriMesh body = makeUvSphere(Vec3f(0, 0, 0), 0.2f, 32, 64);
  const TriMesh sheet = makeQuad(Vec3f(0, 0, 0.23f), Vec3f(0, 0, 1), 0.2f, 10);
  const TriMesh env = dressedEnvelope(body, {&sheet}, 0.004, 0.002);
  ASSERT_GT(env.faces.size(), 1000u);
  // Outward, and more than the sphere alone (4/3 pi r^3 = 0.0335 m^3) by about the shell.
  const double v = signedVolume(env);
  EXPECT_GT(v, 0.0335 * 0.98 + 0.2 * 0.2 * 0.004 * 0.8);
  const PointToMesh d(env);
  EXPECT_LT(d.distance(Vec3f(0.2f, 0, 0)), 0.0015f);          // the body's side
  EXPECT_NEAR(d.distance(Vec3f(0, 0, 0.23f)), 0.002f, 0.001f);  // the sheet, inside its shell
  EXPECT_NEAR(d.distance(Vec3f(0, 0, 0.232f)), 0.0f, 0.001f);   // the shell's outer face
}

TEST(LevelSetMesh, IsOrientedOutwards) {
  const TriMesh body = makeUvSphere(Vec3f(0.1f, 0, 0), 0.1f, 24, 48);
  const TriMesh env = dressedEnvelope(body, {}, 0.004, 0.004);
  EXPECT_NEAR(signedVolume(env), 4.0 / 3.0 * M_PI * 1e-3, 1e-4);
}

}  // namespace
}  // namespace simulcap
