// The canonical TSDF (libcore/volume/CanonicalTsdf.h) on procedural scenes with exact depth:
// projective distances to a plane and a sphere, a voxel warped through a known joint
// transform, the sign beyond the band after the flood fill, label accumulation, and the
// checkpoint state.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "mesh/TriMesh.h"
#include "volume/CanonicalTsdf.h"

namespace simulcap {
namespace {

const PinholeCamera kCamera{640, 480, 525, 525, 319.5, 239.5};

using Warps = std::vector<Eigen::Matrix<double, 3, 4>>;

Warps identityWarps() {
  Warps w(24);
  for (auto& m : w) m << 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0;
  return w;
}

/// @brief Every vertex skinned to @p joint alone.
std::vector<PointSkin> rigidSkin(const TriMesh& m, int joint) {
  PointSkin s;
  s.joints = {static_cast<std::uint8_t>(joint), 0, 0, 0};
  s.weights = {1.0f, 0.0f, 0.0f, 0.0f};
  return std::vector<PointSkin>(m.vertices.size(), s);
}

/// @brief Exact depth of the sphere (@p c, @p r) seen from the origin along +z, 0 off it.
cv::Mat sphereDepth(const Eigen::Vector3d& c, double r) {
  cv::Mat d(kCamera.height, kCamera.width, CV_32FC1, cv::Scalar(0));
  for (int v = 0; v < d.rows; ++v) {
    for (int u = 0; u < d.cols; ++u) {
      const Eigen::Vector3d ray((u - kCamera.cx) / kCamera.fx, (v - kCamera.cy) / kCamera.fy, 1.0);
      const Eigen::Vector3d dir = ray.normalized();
      const double b = dir.dot(c), disc = b * b - (c.squaredNorm() - r * r);
      if (disc < 0) continue;
      d.at<float>(v, u) = static_cast<float>((b - std::sqrt(disc)) * dir.z());  // camera z
    }
  }
  return d;
}

/// @brief The band voxel nearest @p x (canonical metres).
int voxelNear(const CanonicalTsdf& t, const Eigen::Vector3f& x) {
  int best = -1;
  for (int i = 0; i < t.voxelCount(); ++i) {
    if (best < 0 || (t.centre(i) - x).squaredNorm() < (t.centre(best) - x).squaredNorm()) best = i;
  }
  return best;
}

TEST(CanonicalTsdf, ProjectiveDistanceToAPlaneIsExactAndTruncated) {
  // The band from a 30 cm sphere whose front touches z = 2; the depth: the plane z = 2.
  const TriMesh body = makeUvSphere(Vec3f(0, 0, 2.3f), 0.3f, 48, 96);
  CanonicalTsdf tsdf(body, rigidSkin(body, 0), CanonicalTsdfParams{});
  ASSERT_GT(tsdf.voxelCount(), 1000);
  const cv::Mat plane(kCamera.height, kCamera.width, CV_32FC1, cv::Scalar(2.0f));
  const TsdfFrameStats s = tsdf.integrate(identityWarps(), plane, kCamera);
  EXPECT_GT(s.updated, 0);
  int checked = 0;
  for (int i = 0; i < tsdf.voxelCount(); ++i) {
    const Eigen::Vector3f x = tsdf.centre(i);
    if (std::abs(x.x()) > 0.1f || std::abs(x.y()) > 0.1f) continue;
    const float sdf = 2.0f - x.z();
    if (sdf < -0.02f) {
      EXPECT_EQ(tsdf.weight(i), 0.0f);  // hidden behind the surface
    } else {
      EXPECT_NEAR(tsdf.distance(i), std::min(sdf, 0.02f), 1e-6f) << x.transpose();
      EXPECT_NEAR(tsdf.weight(i), (2.5f / 2.0f) * (2.5f / 2.0f), 1e-5f);  // no normals: distance factor
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(CanonicalTsdf, ASphereIsFusedToItsDistanceAndIsInsideBeyondTheBand) {
  const Eigen::Vector3d c(0.05, -0.02, 2.0);
  const double r = 0.3;
  const TriMesh body = makeUvSphere(c.cast<float>(), static_cast<float>(r), 48, 96);
  CanonicalTsdf tsdf(body, rigidSkin(body, 3), CanonicalTsdfParams{});
  tsdf.integrate(identityWarps(), sphereDepth(c, r), kCamera);
  // On the central ray through the sphere's front, the projective distance is the true one.
  const Eigen::Vector3d front = c - r * c.normalized();
  for (double off : {-0.015, -0.005, 0.0, 0.01}) {
    const Eigen::Vector3f x = (front + off * c.normalized()).cast<float>();
    const int i = voxelNear(tsdf, x);
    const Eigen::Vector3d p = tsdf.centre(i).cast<double>();
    const Eigen::Vector3d dir = p.normalized();
    const double b = dir.dot(c), hit = (b - std::sqrt(b * b - (c.squaredNorm() - r * r))) * dir.z();
    // Its own pixel's depth, not the ray's: within a pixel's footprint of the sphere.
    EXPECT_NEAR(tsdf.distance(i), hit - p.z(), 2e-3) << p.transpose();
  }
  // The centre lies 30 cm inside, far beyond the 2 cm inner band: negative after the fill.
  const openvdb::FloatGrid::Ptr grid = tsdf.distanceGrid();
  const openvdb::Coord centre = openvdb::Coord::round(grid->transform().worldToIndex(openvdb::Vec3d(c.x(), c.y(), c.z())));
  EXPECT_LT(grid->tree().getValue(centre), 0.0f);
  const openvdb::Coord far = openvdb::Coord::round(grid->transform().worldToIndex(openvdb::Vec3d(0.0, 0.0, 1.0)));
  EXPECT_GT(grid->tree().getValue(far), 0.0f);  // in front, outside
}

TEST(CanonicalTsdf, AVoxelMovesWithItsJoint) {
  // Joint 5 moves the body 10 cm away and turns it 30 degrees about z: fusing the moved
  // plane gives the canonical voxel the distance it had to the plane before the move.
  const TriMesh body = makeUvSphere(Vec3f(0, 0, 2.3f), 0.3f, 48, 96);
  Warps w = identityWarps();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  w[5].leftCols<3>() = R;
  w[5].col(3) = Eigen::Vector3d(0, 0, 0.1);
  CanonicalTsdf moved(body, rigidSkin(body, 5), CanonicalTsdfParams{});
  CanonicalTsdf still(body, rigidSkin(body, 5), CanonicalTsdfParams{});
  moved.integrate(w, cv::Mat(kCamera.height, kCamera.width, CV_32FC1, cv::Scalar(2.1f)), kCamera);
  still.integrate(identityWarps(), cv::Mat(kCamera.height, kCamera.width, CV_32FC1, cv::Scalar(2.0f)), kCamera);
  int compared = 0;
  for (int i = 0; i < moved.voxelCount(); ++i) {
    const Eigen::Vector3f x = moved.centre(i);
    if (x.head<2>().norm() > 0.1f || still.weight(i) == 0.0f) continue;
    EXPECT_NEAR(moved.distance(i), still.distance(i), 1e-5f);
    ++compared;
  }
  EXPECT_GT(compared, 100);
}

TEST(CanonicalTsdf, LabelsAreCountedNearTheSurfaceOnlyAndTheStateRoundTrips) {
  const TriMesh body = makeUvSphere(Vec3f(0, 0, 2.3f), 0.3f, 48, 96);
  CanonicalTsdf tsdf(body, rigidSkin(body, 0), CanonicalTsdfParams{});
  const cv::Mat plane(kCamera.height, kCamera.width, CV_32FC1, cv::Scalar(2.0f));
  const cv::Mat lower(plane.size(), CV_8UC1, cv::Scalar(2));
  const cv::Mat blue(plane.size(), CV_8UC3, cv::Scalar(255, 0, 0));
  tsdf.integrate(identityWarps(), plane, kCamera, cv::Mat(), lower, blue);
  const std::vector<float> once = tsdf.state();
  const TsdfFrameStats s = tsdf.integrate(identityWarps(), plane, kCamera, cv::Mat(), lower, blue);
  EXPECT_GT(s.labelled, 0);
  for (int i = 0; i < tsdf.voxelCount(); ++i) {
    const Eigen::Vector3f x = tsdf.centre(i);
    if (x.head<2>().norm() > 0.1f) continue;
    const bool near = std::abs(2.0f - x.z()) <= 0.01f;
    EXPECT_NEAR(tsdf.labelFrequency(i, 2), near ? 2 * 1.5625f : 0.0f, 1e-4f) << x.transpose();
    EXPECT_EQ(tsdf.labelFrequency(i, 1), 0.0f);
    EXPECT_EQ(tsdf.labelFrequency(i, 3), 0.0f);
  }
  const openvdb::Vec3SGrid::Ptr color = tsdf.colorGrid();
  const int i = voxelNear(tsdf, Eigen::Vector3f(0, 0, 2.0f));
  EXPECT_NEAR(color->tree().getValue(tsdf.coord(i)).z(), 1.0f, 1e-6f);  // blue, as RGB
  // Restoring the state after one frame and fusing the second again gives the same state.
  CanonicalTsdf again(body, rigidSkin(body, 0), CanonicalTsdfParams{});
  again.restore(once);
  again.integrate(identityWarps(), plane, kCamera, cv::Mat(), lower, blue);
  EXPECT_EQ(again.state(), tsdf.state());
  EXPECT_THROW(again.restore(std::vector<float>(3)), std::invalid_argument);
}

}  // namespace
}  // namespace simulcap
