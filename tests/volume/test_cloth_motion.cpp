// measureClothMotion on quads turned half round by joint 0: the front quad seen at the first
// frame, two back quads first seen after the turn, one 2 cm and one 5 mm off the warp along
// its normal. Exact shares, medians and counts.
#include <gtest/gtest.h>

#include "volume/ClothMotion.h"

namespace simulcap {
namespace {

/// @brief Appends a 10 cm square at x in [x0, x0 + 0.1], y in [0, 0.1], depth z, normal
/// +z (@p towardsPlusZ) or -z.
void addQuad(TriMesh& m, float x0, float z, bool towardsPlusZ) {
  const int b = static_cast<int>(m.vertices.size());
  for (const auto& [x, y] : std::vector<std::pair<float, float>>{{0, 0}, {0.1f, 0}, {0.1f, 0.1f}, {0, 0.1f}})
    m.vertices.emplace_back(x0 + x, y, z);
  if (towardsPlusZ) {
    m.faces.emplace_back(b, b + 1, b + 2), m.faces.emplace_back(b, b + 2, b + 3);
  } else {
    m.faces.emplace_back(b, b + 2, b + 1), m.faces.emplace_back(b, b + 3, b + 2);
  }
}

TEST(ClothMotion, CountsTheBackFirstSeenAfterTheTurnByItsOffsetFromTheWarp) {
  TriMesh first;
  addQuad(first, -0.1f, 2.0f, false);  // the front, facing the camera at the origin
  addQuad(first, -0.1f, 2.2f, true);   // two back quads, facing away
  addQuad(first, 0.0f, 2.2f, true);
  // Joint 0 turns half round about the vertical through (0, 0, 2.1): x -> -x, z -> 4.2 - z.
  Eigen::Matrix<double, 3, 4> turn = Eigen::Matrix<double, 3, 4>::Zero();
  turn(0, 0) = -1, turn(1, 1) = 1, turn(2, 2) = -1, turn(2, 3) = 4.2;
  std::vector<Eigen::Matrix<double, 3, 4>> identity(24, Eigen::Matrix<double, 3, 4>::Identity()), turned(24, turn);
  TriMesh second = first;
  for (std::size_t i = 0; i < second.vertices.size(); ++i) {
    Vec3f& v = second.vertices[i];
    v = Vec3f(-v.x(), v.y(), 4.2f - v.z());
    if (i >= 4) v.z() -= i < 8 ? 0.02f : 0.005f;  // towards the camera: along the live normal
  }
  TriMesh body;  // one triangle bound to joint 0: every garment vertex skins like it
  body.vertices = {Vec3f(0, -1, 2.1f), Vec3f(0.1f, -1, 2.1f), Vec3f(0, -1.1f, 2.1f)};
  body.faces = {Vec3i(0, 1, 2)};
  PointSkin skin;
  skin.weights = {1, 0, 0, 0};
  const ClothMotionStats s = measureClothMotion({first, second}, body, {skin, skin, skin}, {identity, turned}, 0.01, 70.0);
  EXPECT_EQ(s.vertices, 12);
  EXPECT_EQ(s.seenFirst, 4);
  EXPECT_EQ(s.seenLater, 8);
  EXPECT_DOUBLE_EQ(s.laterFirstViewWithin, 0.5);  // the 5 mm quad
  EXPECT_DOUBLE_EQ(s.laterBestViewWithin, 0.5);
  ASSERT_EQ(s.medianMm.size(), 2u);
  EXPECT_NEAR(s.medianMm[0], 0.0, 1e-4);   // the first frame is its own warp
  EXPECT_NEAR(s.medianMm[1], 20.0, 1e-3);  // 4 at 5 mm, 4 at 20 mm facing: the upper median
  EXPECT_NEAR(s.p90Mm[1], 20.0, 1e-3);
  EXPECT_THROW(measureClothMotion({first, second}, body, {skin}, {identity, turned}), std::invalid_argument);
}

}  // namespace
}  // namespace simulcap
