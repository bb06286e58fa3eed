// The canonical TSDF (libcore/volume/CanonicalTsdf.h) on procedural scenes with exact depth:
// projective distances to a plane and a sphere, a voxel warped through a known joint
// transform, the sign beyond the band after the flood fill, label accumulation, and the
// checkpoint state; the embedded deformation (EmbeddedDeformation.h): bindings, a known
// displacement's normal part recovered from exact depth, a displaced integration, thread independence.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <cmath>

#include "mesh/TriMesh.h"
#include "config/Config.h"
#include "volume/CanonicalTsdf.h"
#include "volume/EmbeddedDeformation.h"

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

/// @brief Camera-frame unit normals of the sphere (@p c, @p r) where @p depth has a point.
cv::Mat sphereNormals(const cv::Mat& depth, const Eigen::Vector3d& c, double r) {
  cv::Mat n(depth.size(), CV_32FC3, cv::Scalar::all(0));
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const float z = depth.at<float>(v, u);
      if (!(z > 0)) continue;
      const Eigen::Vector3d p((u - kCamera.cx) * z / kCamera.fx, (v - kCamera.cy) * z / kCamera.fy, z);
      const Eigen::Vector3d m = (p - c) / r;
      n.at<cv::Vec3f>(v, u) = cv::Vec3f(m.x(), m.y(), m.z());
    }
  return n;
}

TEST(EmbeddedDeformation, BindsToNearNodesOfCompatibleJointsOnly) {
  const TriMesh body = makeUvSphere(Vec3f(0, 0, 2.3f), 0.3f, 48, 96);
  std::vector<PointSkin> skin = rigidSkin(body, 0);  // pelvis
  for (std::size_t i = 0; i < body.vertices.size(); ++i) {
    if (body.vertices[i].x() > 0.1f) skin[i].joints[0] = 20;  // left wrist: not next to the pelvis
  }
  EmbeddedDeformationParams params;
  const EmbeddedDeformation ed(body, skin, params);
  ASSERT_GT(ed.nodeCount(), 100);
  std::vector<Eigen::Vector3f> points;
  std::vector<PointSkin> skins;
  for (std::size_t i = 0; i < body.vertices.size(); i += 7) points.push_back(body.vertices[i]), skins.push_back(skin[i]);
  const std::vector<NodeBinding> b = ed.bind(points, skins);
  int bound = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    float sum = 0;
    for (int q = 0; q < 4; ++q) {
      if (b[i].nodes[q] < 0) continue;
      sum += b[i].weights[q];
      EXPECT_LE((ed.node(b[i].nodes[q]) - points[i]).norm(), 2 * params.nodeSpacingM + 1e-6);
      EXPECT_EQ(ed.nodeJoint(b[i].nodes[q]), dominantJoint(skins[i]));
    }
    if (sum > 0) {
      ++bound;
      EXPECT_NEAR(sum, 1.0f, 1e-5f);
    }
  }
  EXPECT_EQ(bound, static_cast<int>(b.size()));
  for (const auto& [j, k] : ed.edges()) EXPECT_EQ(ed.nodeJoint(j), ed.nodeJoint(k));
}

TEST(EmbeddedDeformation, MovesTheSurfaceOntoAShiftedObservation) {
  // The canonical surface: a sphere; the frame's depth: the same sphere moved by delta (the
  // cloth moved on a body that did not). Exact depth, identity warps.
  const Eigen::Vector3d c(0, 0, 2.3), delta(0.004, -0.003, -0.008);
  const TriMesh body = makeUvSphere(Vec3f(0, 0, 2.3f), 0.3f, 48, 96);
  const std::vector<PointSkin> skin = rigidSkin(body, 0);
  EmbeddedDeformationParams params;
  params.iterations = 5;
  EmbeddedDeformation ed(body, skin, params);
  // Surface points about 5 mm apart, as the fused surface's voxels.
  const TriMesh dense = makeUvSphere(Vec3f(0, 0, 2.3f), 0.3f, 192, 384);
  std::vector<Eigen::Vector3f> points, normals;
  std::vector<PointSkin> skins;
  for (const Vec3f& v : dense.vertices) {
    const Eigen::Vector3f n = (v - Vec3f(0, 0, 2.3f)).normalized();
    if (n.z() > -0.2f) continue;  // the front (facing the camera at the origin)
    points.push_back(v), normals.push_back(n), skins.push_back(skin.front());
  }
  const std::vector<NodeBinding> b = ed.bind(points, skins);
  const cv::Mat depth = sphereDepth(c + delta, 0.3);
  const cv::Mat depthNormals = sphereNormals(depth, c + delta, 0.3);
  auto fitWith = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    EmbeddedDeformation copy = ed;
    const DeformationFitStats s = copy.fit(points, normals, skins, b, identityWarps(), depth, depthNormals, kCamera);
    return std::make_pair(s, copy.translations());
  };
  const auto [stats, t] = fitWith(2);
  const auto [stats1, t1] = fitWith(1);  // the same translations for one thread
  ASSERT_EQ(t1.size(), t.size());
  for (std::size_t j = 0; j < t.size(); ++j) EXPECT_EQ(t1[j], t[j]);
  EXPECT_EQ(stats1.cgIterations, stats.cgIterations);
  EXPECT_GT(stats.rmsBeforeM, 0.005);
  EXPECT_LT(stats.rmsAfterM, 0.0005);
  ed.setTranslations(t);
  int checked = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (normals[i].z() > -0.8f) continue;  // the middle of the cap: well inside the observed part
    // Point-to-plane pairs see the shift along the normal only: a tangential slide of a
    // node leaves the surface where it is, and the regularisers keep it small.
    EXPECT_NEAR(normals[i].cast<double>().dot(ed.displacement(b[i]).cast<double>()), normals[i].cast<double>().dot(delta), 0.001) << i;
    ++checked;
  }
  EXPECT_GT(checked, 100);
  // Bare skin does not slide: with every point's votes skin, lambda_skin holds the nodes.
  EmbeddedDeformationParams held = params;
  held.lambdaSkin = 1e4;
  EmbeddedDeformation skinOnly(body, skin, held);
  const std::vector<float> allSkin(points.size(), 1.0f);
  const DeformationFitStats s = skinOnly.fit(points, normals, skins, b, identityWarps(), depth, depthNormals, kCamera, &allSkin);
  EXPECT_LT(s.maxTranslationM, 0.001);
  EXPECT_GT(stats.maxTranslationM, 0.005);
}

TEST(EmbeddedDeformation, IntegrationReadsTheDepthAtTheDisplacedVoxel) {
  // A plane at z = 2 and every voxel displaced 1 cm towards the camera: each voxel's
  // distance is that of the point 1 cm nearer, 1 cm more than without.
  const TriMesh body = makeUvSphere(Vec3f(0, 0, 2.3f), 0.3f, 48, 96);
  CanonicalTsdfParams params;
  params.truncationM = 0.05;
  CanonicalTsdf plain(body, rigidSkin(body, 0), params), moved(body, rigidSkin(body, 0), params);
  const cv::Mat depth(kCamera.height, kCamera.width, CV_32FC1, cv::Scalar(2.0f));
  const std::vector<Eigen::Vector3f> d(moved.voxelCount(), Eigen::Vector3f(0, 0, -0.01f));
  plain.integrate(identityWarps(), depth, kCamera);
  moved.integrate(identityWarps(), depth, kCamera, cv::Mat(), cv::Mat(), cv::Mat(), &d);
  int checked = 0;
  for (int i = 0; i < plain.voxelCount(); ++i) {
    if (!(plain.weight(i) > 0) || !(moved.weight(i) > 0) || std::abs(plain.distance(i)) > 0.03f) continue;
    EXPECT_NEAR(moved.distance(i), plain.distance(i) + 0.01f, 1e-5f);
    ++checked;
  }
  EXPECT_GT(checked, 1000);
  const std::vector<Eigen::Vector3f> wrong(3);
  EXPECT_THROW(moved.integrate(identityWarps(), depth, kCamera, cv::Mat(), cv::Mat(), cv::Mat(), &wrong),
               std::invalid_argument);
}

TEST(EmbeddedDeformationParams, DefaultsFileMatchesTheStructDefaults) {
  Config c = Config::loadDefaults(Config::defaultDirectory() / "default.jsonc");
  const EmbeddedDeformationParams p = EmbeddedDeformationParams::fromConfig(c), d;
  EXPECT_EQ(p.enabled, d.enabled);
  EXPECT_EQ(p.nodeSpacingM, d.nodeSpacingM);
  EXPECT_EQ(p.nodesPerPoint, d.nodesPerPoint);
  EXPECT_EQ(p.graphNeighbours, d.graphNeighbours);
  EXPECT_EQ(p.iterations, d.iterations);
  EXPECT_EQ(p.maxDistanceM, d.maxDistanceM);
  EXPECT_EQ(p.minNormalCos, d.minNormalCos);
  EXPECT_EQ(p.robustScaleM, d.robustScaleM);
  EXPECT_EQ(p.lambdaSmooth, d.lambdaSmooth);
  EXPECT_EQ(p.lambdaTemporal, d.lambdaTemporal);
  EXPECT_EQ(p.lambdaZero, d.lambdaZero);
  EXPECT_EQ(p.lambdaSkin, d.lambdaSkin);
  EXPECT_EQ(p.maxCgIterations, d.maxCgIterations);
  EXPECT_EQ(p.cgTolerance, d.cgTolerance);
  EXPECT_TRUE(p.validate().empty());
  c.set("fuse.deformation.nodes_per_point=5");
  EXPECT_NE(EmbeddedDeformationParams::fromConfig(c).validate().find("nodes_per_point"), std::string::npos);
}

}  // namespace
}  // namespace simulcap
