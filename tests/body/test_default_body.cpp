#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "TempDir.h"
#include "body/BodyModelIO.h"
#include "body/DefaultBody.h"
#include "mesh/MeshChecks.h"
#include "body/Kinematics.h"
#include "io/PngIO.h"
#include "render/MeshPreview.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace simulcap {
namespace {

/// @brief One generation shared by the tests of this binary (about a second).
const BodyModel& body() {
  static const BodyModel model = makeDefaultBody();
  return model;
}

std::vector<Vec3f> shaped(const BodyModel& m, const Eigen::VectorXf& beta) {
  const Eigen::VectorXf v =
      Eigen::Map<const Eigen::VectorXf>(m.templateVertices[0].data(), 3 * m.vertexCount()) +
      m.shapeDirs * beta;
  std::vector<Vec3f> out(m.vertexCount());
  for (int i = 0; i < m.vertexCount(); ++i) out[i] = v.segment<3>(3 * i);
  return out;
}

Eigen::VectorXf coefficients(int c, float value) {
  Eigen::VectorXf beta = Eigen::VectorXf::Zero(body().shapeCount());
  if (c >= 0) beta[c] = value;
  return beta;
}

JointPositions regress(const BodyModel& m, const std::vector<Vec3f>& v) {
  JointPositions j;
  for (int k = 0; k < kJointCount; ++k) {
    j[k].setZero();
    for (const auto& [i, w] : m.jointRegressor[k]) j[k] += double(w) * v[i].cast<double>();
  }
  return j;
}

/// @brief Body frame (y up, facing +z) to the preview's camera frame (y down, looking
/// along +z at the body's front).
TriMesh previewMesh(const BodyModel& m, const std::vector<Vec3f>& v, bool colourParts) {
  TriMesh mesh;
  mesh.faces = m.faces;
  for (const Vec3f& p : v) mesh.vertices.emplace_back(p.x(), -p.y(), -p.z());
  if (colourParts) {
    static const int kColours[16][3] = {
        {230, 190, 160}, {200, 160, 130}, {70, 110, 200}, {90, 150, 230},
        {90, 150, 230},  {230, 200, 80},  {230, 200, 80}, {220, 120, 120},
        {220, 120, 120}, {60, 60, 60},    {80, 170, 90},  {80, 170, 90},
        {160, 90, 180},  {160, 90, 180},  {200, 80, 40},  {200, 80, 40}};
    for (int i = 0; i < m.vertexCount(); ++i) {
      const int* c = kColours[static_cast<int>(m.partLabels[i])];
      // Darken the right side a little so that left and right are told apart.
      const bool right = v[i].x() < 0.0f;
      const float f = right ? 0.8f : 1.0f;
      mesh.colors.emplace_back(static_cast<std::uint8_t>(c[0] * f),
                               static_cast<std::uint8_t>(c[1] * f),
                               static_cast<std::uint8_t>(c[2] * f));
    }
  }
  return mesh;
}

/// @brief Indices of the vertices with a body part in @p parts.
std::vector<int> verticesOf(const BodyModel& m, std::initializer_list<BodyPart> parts) {
  std::vector<int> out;
  for (int i = 0; i < m.vertexCount(); ++i) {
    if (std::find(parts.begin(), parts.end(), m.partLabels[i]) != parts.end()) out.push_back(i);
  }
  return out;
}

double minDistance(const std::vector<Vec3f>& v, const std::vector<int>& a,
                   const std::vector<int>& b) {
  double best = INFINITY;
  for (int i : a)
    for (int j : b) best = std::min(best, double((v[i] - v[j]).norm()));
  return best;
}

/// @brief Extent along x of the vertices within 1 cm of height @p y.
double widthAt(const std::vector<Vec3f>& v, double y) {
  float lo = INFINITY, hi = -INFINITY;
  for (const Vec3f& p : v) {
    if (std::abs(p.y() - y) < 0.01) lo = std::min(lo, p.x()), hi = std::max(hi, p.x());
  }
  return hi - lo;
}

/// @brief Perimeter of the convex hull of the torso cross-section at height @p y (the
/// arms are far from the torso in the T-pose, and only vertices with |x| < 0.25 count).
double girthAt(const std::vector<Vec3f>& v, double y) {
  std::vector<cv::Point2f> pts;
  for (const Vec3f& p : v) {
    if (std::abs(p.y() - y) < 0.01 && std::abs(p.x()) < 0.25) pts.emplace_back(p.x(), p.z());
  }
  std::vector<cv::Point2f> hull;
  cv::convexHull(pts, hull);
  double len = 0.0;
  for (std::size_t k = 0; k < hull.size(); ++k) {
    const cv::Point2f d = hull[k] - hull[(k + 1) % hull.size()];
    len += std::hypot(d.x, d.y);
  }
  return len;
}

double enclosedVolume(const std::vector<Vec3f>& v, const std::vector<Vec3i>& faces) {
  double vol = 0.0;
  for (const Vec3i& f : faces) {
    vol += v[f[0]].cast<double>().dot(v[f[1]].cast<double>().cross(v[f[2]].cast<double>()));
  }
  return vol / 6.0;
}

double height(const std::vector<Vec3f>& v) {
  float lo = INFINITY, hi = -INFINITY;
  for (const Vec3f& p : v) lo = std::min(lo, p.y()), hi = std::max(hi, p.y());
  return hi - lo;
}

TEST(DefaultBody, IsAValidModelOfTheRightSize) {
  const BodyModel& m = body();
  EXPECT_EQ(validateBodyModel(m), "");
  EXPECT_EQ(m.name, "simulcap-default");
  EXPECT_GE(m.vertexCount(), 7000);
  EXPECT_LE(m.vertexCount(), 15000);
  EXPECT_EQ(m.faces.size(), 2u * m.vertexCount() - 4u);  // closed genus-0 surface
  ASSERT_EQ(m.shapeCount(), 10);
  ASSERT_EQ(m.shapeNames.size(), 10u);
  const auto& params = defaultBodyShapeParameters();
  for (int c = 0; c < 10; ++c) EXPECT_EQ(m.shapeNames[c], params[c].name);
  EXPECT_EQ(m.shapeNames[0], "height");
  EXPECT_EQ(m.shapeNames[7], "leg_length");
}

TEST(DefaultBody, MeanIsAClosedManifoldWithoutSelfIntersections) {
  const BodyModel& m = body();
  EXPECT_EQ(closedManifoldProblem(m.vertexCount(), m.faces), "");
  EXPECT_FALSE(meshSelfIntersects(m.templateVertices, m.faces));
  EXPECT_GT(enclosedVolume(m.templateVertices, m.faces), 0.04);  // outward faces, ~65 l
  EXPECT_LT(enclosedVolume(m.templateVertices, m.faces), 0.09);
}

TEST(DefaultBody, ManifoldCheckFindsProblems) {
  const std::vector<Vec3i> tetra = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  EXPECT_EQ(closedManifoldProblem(4, tetra), "");
  std::vector<Vec3i> open(tetra.begin(), tetra.end() - 1);
  EXPECT_NE(closedManifoldProblem(4, open).find("boundary"), std::string::npos);
  std::vector<Vec3i> flipped = tetra;
  std::swap(flipped[0][1], flipped[0][2]);
  EXPECT_NE(closedManifoldProblem(4, flipped), "");
  std::vector<Vec3i> two = tetra;
  for (const Vec3i& f : tetra) two.push_back(f + Vec3i::Constant(4));
  EXPECT_NE(closedManifoldProblem(8, two).find("components"), std::string::npos);
  EXPECT_NE(closedManifoldProblem(5, tetra).find("unreferenced"), std::string::npos);
}

TEST(DefaultBody, ShapeSamplesStayWatertightAndApart) {
  const BodyModel& m = body();
  const std::vector<int> leftLeg =
      verticesOf(m, {BodyPart::kLeftThigh, BodyPart::kLeftShin, BodyPart::kLeftFoot});
  const std::vector<int> rightLeg =
      verticesOf(m, {BodyPart::kRightThigh, BodyPart::kRightShin, BodyPart::kRightFoot});
  const std::vector<int> leftArm = verticesOf(m, {BodyPart::kLeftForearm, BodyPart::kLeftHand});
  const std::vector<int> torso = verticesOf(m, {BodyPart::kTorso, BodyPart::kPelvis});
  std::vector<Eigen::VectorXf> samples;
  for (int c = 0; c < m.shapeCount(); ++c) {
    samples.push_back(coefficients(c, 2.0f));
    samples.push_back(coefficients(c, -2.0f));
  }
  // Combined extremes that close the gaps: heavy with wide hips, narrow and heavy.
  Eigen::VectorXf heavy = coefficients(1, 2.0f);
  heavy[3] = 2.0f, heavy[4] = 2.0f, heavy[5] = 2.0f;
  samples.push_back(heavy);
  Eigen::VectorXf narrow = coefficients(1, 2.0f);
  narrow[3] = -2.0f, narrow[0] = -2.0f, narrow[2] = -2.0f;
  samples.push_back(narrow);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const std::vector<Vec3f> v = shaped(m, samples[k]);
    SCOPED_TRACE("sample " + std::to_string(k));
    EXPECT_FALSE(meshSelfIntersects(v, m.faces));
    EXPECT_GT(enclosedVolume(v, m.faces), 0.03);
    EXPECT_GT(minDistance(v, leftLeg, rightLeg), 0.01);  // the crotch gap stays open
    EXPECT_GT(minDistance(v, leftArm, torso), 0.15);
  }
}

TEST(DefaultBody, MeanProportions) {
  const BodyModel& m = body();
  const std::vector<Vec3f>& v = m.templateVertices;
  const JointPositions j = regress(m, v);
  float lo = INFINITY;
  for (const Vec3f& p : v) lo = std::min(lo, p.y());
  EXPECT_NEAR(lo, 0.0, 0.003);  // soles on the floor
  EXPECT_GT(height(v), 1.6);
  EXPECT_LT(height(v), 1.8);
  EXPECT_GT(j[kPelvis].y(), 0.85);
  EXPECT_LT(j[kPelvis].y(), 1.05);
  EXPECT_NEAR(j[kPelvis].x(), 0.0, 1e-4);
  EXPECT_GT(j[kLeftHip].x(), 0.0);  // left is +x
  EXPECT_GT(j[kLeftWrist].x(), 0.6);
  EXPECT_NEAR(j[kLeftWrist].y(), j[kLeftShoulder].y(), 0.03);  // T-pose: arms horizontal
  EXPECT_GT(j[kHead].y(), j[kNeck].y());
  EXPECT_GT(j[kLeftFoot].z(), j[kLeftAnkle].z());  // toes forward (+z)
  // Arm span about the stature, shoulders wider than hips, a waist.
  float xlo = INFINITY, xhi = -INFINITY;
  for (const Vec3f& p : v) xlo = std::min(xlo, p.x()), xhi = std::max(xhi, p.x());
  EXPECT_NEAR(xhi - xlo, height(v), 0.1);
  EXPECT_LT(widthAt(v, 1.05), widthAt(v, 0.87));
  EXPECT_LT(girthAt(v, 1.05), girthAt(v, 1.25));
  // Mass of the extremities (volume fractions of the whole body, about 0.6% per hand and
  // 1.4% per foot in adults; the head about 7%).
  const double total = enclosedVolume(v, m.faces);
  // The parts are not closed meshes: use the ellipsoid inscribed in the bounding box of
  // each part's vertices (pi/6 dx dy dz).
  auto partVolume = [&](BodyPart part) {
    Eigen::AlignedBox3f box;
    for (int i = 0; i < m.vertexCount(); ++i) {
      if (m.partLabels[i] == part) box.extend(v[i]);
    }
    const Eigen::Vector3f d = box.sizes();
    return M_PI / 6.0 * d.x() * d.y() * d.z();
  };
  EXPECT_GT(partVolume(BodyPart::kLeftHand) / total, 0.003);
  EXPECT_LT(partVolume(BodyPart::kLeftHand) / total, 0.02);
  EXPECT_GT(partVolume(BodyPart::kLeftFoot) / total, 0.006);
  EXPECT_LT(partVolume(BodyPart::kLeftFoot) / total, 0.04);
  EXPECT_GT(partVolume(BodyPart::kHead) / total, 0.04);
  EXPECT_LT(partVolume(BodyPart::kHead) / total, 0.12);
}

TEST(DefaultBody, EveryBodyPartIsPresentAndSided) {
  const BodyModel& m = body();
  std::array<int, static_cast<int>(BodyPart::kCount)> count{};
  for (int i = 0; i < m.vertexCount(); ++i) {
    ++count[static_cast<int>(m.partLabels[i])];
    const BodyPart p = m.partLabels[i];
    const float x = m.templateVertices[i].x();
    const std::string name = kBodyPartNames[static_cast<int>(p)];
    if (name.rfind("left_", 0) == 0) {
      EXPECT_GT(x, 0.0f) << i;
    }
    if (name.rfind("right_", 0) == 0) {
      EXPECT_LT(x, 0.0f) << i;
    }
  }
  for (int p = 0; p < static_cast<int>(BodyPart::kCount); ++p) {
    EXPECT_GT(count[p], 20) << kBodyPartNames[p];
  }
}

/// @brief Coarse anatomical region of a joint: 0 spine/head, 1 left leg, 2 right leg,
/// 3 left arm, 4 right arm.
int jointRegion(int j) {
  switch (j) {
    case kLeftHip:
    case kLeftKnee:
    case kLeftAnkle:
    case kLeftFoot:
      return 1;
    case kRightHip:
    case kRightKnee:
    case kRightAnkle:
    case kRightFoot:
      return 2;
    case kLeftShoulder:
    case kLeftElbow:
    case kLeftWrist:
    case kLeftHand:
      return 3;
    case kRightShoulder:
    case kRightElbow:
    case kRightWrist:
    case kRightHand:
      return 4;
    default:
      return 0;
  }
}

double distanceToSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

/// @brief Distance from @p p to the bones that joint @p k rotates (to each child; a leaf
/// joint counts as a point).
double distanceToBones(const Eigen::Vector3d& p, const JointPositions& j, int k) {
  double best = (p - j[k]).norm();
  for (int c = 0; c < kJointCount; ++c) {
    if (kJointParents[c] == k) best = std::min(best, distanceToSegment(p, j[k], j[c]));
  }
  return best;
}

TEST(DefaultBody, SkinWeightsAreNormalisedSparseAndLocal) {
  const BodyModel& m = body();
  const JointPositions j = regress(m, m.templateVertices);
  int bad = 0;
  for (int i = 0; i < m.vertexCount(); ++i) {
    double sum = 0.0;
    std::set<int> used;
    for (int s = 0; s < kMaxInfluences; ++s) {
      const float w = m.skinWeights[i][s];
      ASSERT_GE(w, 0.0f);
      sum += w;
      if (w > 0.0f) {
        EXPECT_TRUE(used.insert(m.skinJoints[i][s]).second) << "duplicate joint";
      }
    }
    EXPECT_NEAR(sum, 1.0, 1e-5);
    const Vec3f& p = m.templateVertices[i];
    const BodyPart part = m.partLabels[i];
    for (int s = 0; s < kMaxInfluences; ++s) {
      if (m.skinWeights[i][s] <= 0.05f) continue;
      const int joint = m.skinJoints[i][s];
      const int region = jointRegion(joint);
      bool ok = true;
      // Nothing on one side bound to the other side's leg or arm.
      if (p.x() > 0.05f && (region == 2 || region == 4)) ok = false;
      if (p.x() < -0.05f && (region == 1 || region == 3)) ok = false;
      // Legs never to the arms and arms never to the legs.
      const bool legPart = part == BodyPart::kLeftThigh || part == BodyPart::kRightThigh ||
                           part == BodyPart::kLeftShin || part == BodyPart::kRightShin ||
                           part == BodyPart::kLeftFoot || part == BodyPart::kRightFoot;
      const bool armPart = part == BodyPart::kLeftUpperArm || part == BodyPart::kRightUpperArm ||
                           part == BodyPart::kLeftForearm || part == BodyPart::kRightForearm ||
                           part == BodyPart::kLeftHand || part == BodyPart::kRightHand;
      if (legPart && region >= 3) ok = false;
      if (armPart && (region == 1 || region == 2)) ok = false;
      // Torso and pelvis never to the elbows, wrists, hands, knees, ankles or feet.
      if (part == BodyPart::kTorso || part == BodyPart::kPelvis) {
        ok = ok && joint != kLeftElbow && joint != kRightElbow && joint != kLeftWrist &&
             joint != kRightWrist && joint != kLeftHand && joint != kRightHand &&
             joint != kLeftKnee && joint != kRightKnee && joint != kLeftAnkle &&
             joint != kRightAnkle && joint != kLeftFoot && joint != kRightFoot;
      }
      // Hands and feet never to the spine, head or pelvis.
      if (part == BodyPart::kLeftHand || part == BodyPart::kRightHand ||
          part == BodyPart::kLeftFoot || part == BodyPart::kRightFoot) {
        ok = ok && region != 0;
      }
      // And never far from the bones the joint moves.
      ok = ok && distanceToBones(p.cast<double>(), j, joint) < 0.3;
      if (!ok && ++bad < 10) {
        ADD_FAILURE() << "vertex " << i << " (" << kBodyPartNames[static_cast<int>(part)]
                      << ") bound to " << kJointNames[joint] << " with " << m.skinWeights[i][s];
      }
    }
  }
  EXPECT_EQ(bad, 0);
  // The inner thighs follow their own hip: 3 cm below the crotch not even a small weight
  // of the other leg (both hips share the crotch itself).
  float crotch = INFINITY;
  for (const Vec3f& p : m.templateVertices) {
    if (std::abs(p.x()) < 0.005f && p.y() > 0.5f && p.y() < 1.0f) crotch = std::min(crotch, p.y());
  }
  EXPECT_GT(crotch, 0.7f);
  EXPECT_LT(crotch, 0.85f);
  for (const auto& [part, otherRegion] :
       {std::pair{BodyPart::kLeftThigh, 2}, std::pair{BodyPart::kRightThigh, 1}}) {
    for (int i : verticesOf(m, {part})) {
      if (m.templateVertices[i].y() > crotch - 0.03f) continue;
      for (int s = 0; s < kMaxInfluences; ++s) {
        if (m.skinWeights[i][s] > 0.0f) {
          EXPECT_NE(jointRegion(m.skinJoints[i][s]), otherRegion) << i;
        }
      }
    }
  }
}

TEST(DefaultBody, SkinWeightsAreSmooth) {
  // No joint's weight changes faster than 1 per 2 cm of surface between neighbours (bone
  // heat varies on the scale of the distance to the bone: ~1.5 cm at the knuckles).
  const BodyModel& m = body();
  auto weightOf = [&](int i, int joint) {
    float w = 0.0f;
    for (int s = 0; s < kMaxInfluences; ++s) {
      if (m.skinJoints[i][s] == joint) w += m.skinWeights[i][s];
    }
    return w;
  };
  double worst = 0.0, worstJump = 0.0;
  for (const Vec3i& f : m.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      const double len = (m.templateVertices[a] - m.templateVertices[b]).norm();
      for (int s = 0; s < kMaxInfluences; ++s) {
        const int joint = m.skinJoints[a][s];
        const double dw = std::abs(weightOf(a, joint) - weightOf(b, joint));
        worst = std::max(worst, dw / len);
        worstJump = std::max(worstJump, dw);
      }
    }
  }
  EXPECT_LT(worst, 50.0);     // per metre
  EXPECT_LT(worstJump, 0.4);  // per edge
}

TEST(DefaultBody, RegressorReproducesTheGeneratorJoints) {
  const BodyModel& m = body();
  for (int k = 0; k < kJointCount; ++k) {
    ASSERT_FALSE(m.jointRegressor[k].empty()) << kJointNames[k];
    double sum = 0.0;
    for (const auto& [i, w] : m.jointRegressor[k]) {
      EXPECT_GE(w, 0.0f);
      sum += w;
    }
    EXPECT_NEAR(sum, 1.0, 1e-5) << kJointNames[k];
  }
  const JointPositions mean = regress(m, m.templateVertices);
  const JointPositions gen = defaultBodyGeneratorJoints();
  for (int k = 0; k < kJointCount; ++k) {
    EXPECT_LT((mean[k] - gen[k]).norm(), 1e-4) << kJointNames[k];
  }
  // Joints follow shape: within 1 cm of the generator's at 2 sd in each coefficient.
  for (int c = 0; c < m.shapeCount(); ++c) {
    for (float sd : {-2.0f, 2.0f}) {
      const JointPositions r = regress(m, shaped(m, coefficients(c, sd)));
      const JointPositions g = defaultBodyGeneratorJoints(coefficients(c, sd).cast<double>());
      for (int k = 0; k < kJointCount; ++k) {
        EXPECT_LT((r[k] - g[k]).norm(), 0.01)
            << m.shapeNames[c] << " " << sd << " " << kJointNames[k];
      }
    }
  }
}

TEST(DefaultBody, ShapeCoefficientsDoWhatTheirNamesSay) {
  const BodyModel& m = body();
  const std::vector<Vec3f>& v0 = m.templateVertices;
  const JointPositions j0 = regress(m, v0);
  auto at = [&](const char* name) {
    const int c = static_cast<int>(std::find(m.shapeNames.begin(), m.shapeNames.end(), name) -
                                   m.shapeNames.begin());
    return shaped(m, coefficients(c, 1.0f));
  };
  auto legLength = [](const JointPositions& j) { return j[kLeftHip].y() - j[kLeftAnkle].y(); };
  auto armLength = [](const JointPositions& j) {
    return (j[kLeftWrist] - j[kLeftShoulder]).norm();
  };
  auto shoulders = [](const JointPositions& j) {
    return (j[kLeftShoulder] - j[kRightShoulder]).norm();
  };
  auto torso = [](const JointPositions& j) { return j[kNeck].y() - j[kPelvis].y(); };
  {
    const auto v = at("height");
    EXPECT_NEAR(height(v) - height(v0), 0.07, 0.01);
  }
  {
    const auto v = at("weight");
    EXPECT_GT(enclosedVolume(v, m.faces) / enclosedVolume(v0, m.faces), 1.08);
    EXPECT_NEAR(height(v), height(v0), 0.005);
    EXPECT_GT(girthAt(v, 1.05), girthAt(v0, 1.05) + 0.04);
  }
  {
    const auto v = at("shoulder_width");
    EXPECT_NEAR(shoulders(regress(m, v)) - shoulders(j0), 0.02, 0.004);
    EXPECT_NEAR(widthAt(v, 0.87), widthAt(v0, 0.87), 0.004);
  }
  {
    const auto v = at("hip_width");
    EXPECT_NEAR(widthAt(v, 0.87) - widthAt(v0, 0.87), 0.020, 0.004);
    EXPECT_NEAR(shoulders(regress(m, v)), shoulders(j0), 0.002);
  }
  {
    const auto v = at("chest");
    EXPECT_NEAR(girthAt(v, 1.25) - girthAt(v0, 1.25), 0.06, 0.02);
    EXPECT_NEAR(girthAt(v, 0.9), girthAt(v0, 0.9), 0.01);
  }
  {
    const auto v = at("waist");
    EXPECT_NEAR(girthAt(v, 1.05) - girthAt(v0, 1.05), 0.072, 0.01);
    EXPECT_NEAR(girthAt(v, 1.3), girthAt(v0, 1.3), 0.015);
  }
  {
    const auto v = at("arm_length");
    EXPECT_NEAR(armLength(regress(m, v)) - armLength(j0), 0.025, 0.005);
    EXPECT_NEAR(height(v), height(v0), 0.003);
  }
  {
    const auto v = at("leg_length");
    EXPECT_NEAR(legLength(regress(m, v)) - legLength(j0), 0.027, 0.005);
    EXPECT_NEAR(height(v) - height(v0), 0.027, 0.006);
    EXPECT_NEAR(torso(regress(m, v)), torso(j0), 0.003);
  }
  {
    const auto v = at("torso_length");
    EXPECT_NEAR(torso(regress(m, v)) - torso(j0), 0.022, 0.004);
    EXPECT_NEAR(legLength(regress(m, v)), legLength(j0), 0.002);
  }
  {
    const auto v = at("head_size");
    const std::vector<int> head = verticesOf(m, {BodyPart::kHead});
    auto headWidth = [&](const std::vector<Vec3f>& p) {
      float lo = INFINITY, hi = -INFINITY;
      for (int i : head) lo = std::min(lo, p[i].x()), hi = std::max(hi, p[i].x());
      return hi - lo;
    };
    EXPECT_NEAR(headWidth(v) / headWidth(v0), 1.035, 0.01);
    EXPECT_NEAR(legLength(regress(m, v)), legLength(j0), 0.001);
  }
}

TEST(DefaultBody, IsDeterministic) {
  const BodyModel& a = body();
  const BodyModel b = makeDefaultBody();
  ASSERT_EQ(a.vertexCount(), b.vertexCount());
  ASSERT_EQ(a.faces.size(), b.faces.size());
  EXPECT_EQ(std::memcmp(a.templateVertices.data(), b.templateVertices.data(),
                        sizeof(Vec3f) * a.vertexCount()),
            0);
  EXPECT_EQ(std::memcmp(a.faces.data(), b.faces.data(), sizeof(Vec3i) * a.faces.size()), 0);
  ASSERT_EQ(a.shapeDirs.size(), b.shapeDirs.size());
  EXPECT_EQ(std::memcmp(a.shapeDirs.data(), b.shapeDirs.data(), sizeof(float) * a.shapeDirs.size()),
            0);
  EXPECT_EQ(std::memcmp(a.skinWeights.data(), b.skinWeights.data(),
                        sizeof(a.skinWeights[0]) * a.vertexCount()),
            0);
  EXPECT_EQ(std::memcmp(a.skinJoints.data(), b.skinJoints.data(),
                        sizeof(a.skinJoints[0]) * a.vertexCount()),
            0);
  EXPECT_TRUE(a.partLabels == b.partLabels);
  for (int k = 0; k < kJointCount; ++k) EXPECT_TRUE(a.jointRegressor[k] == b.jointRegressor[k]);
}

TEST(DefaultBody, FrontSilhouetteShowsTheGapBetweenTheLegs) {
  const BodyModel& m = body();
  const TriMesh mesh = previewMesh(m, m.templateVertices, false);
  MeshPreviewOptions opt;
  opt.views = 1;
  opt.width = opt.height = 400;
  const cv::Mat img = renderMeshPreview({&mesh}, opt);
  auto body = [&](int u, int v) { return img.at<cv::Vec3b>(v, u) != cv::Vec3b(40, 40, 40); };
  int top = img.rows, bottom = -1, centreBottom = -1;
  const int centre = img.cols / 2;
  for (int v = 0; v < img.rows; ++v) {
    for (int u = 0; u < img.cols; ++u) {
      if (!body(u, v)) continue;
      top = std::min(top, v), bottom = std::max(bottom, v);
      if (std::abs(u - centre) <= 1) centreBottom = std::max(centreBottom, v);
    }
  }
  ASSERT_GT(bottom, top);
  // The crotch is at about 46% of the stature: the centre column is empty below it.
  const double gap = double(bottom - centreBottom) / (bottom - top);
  EXPECT_GT(gap, 0.38);
  EXPECT_LT(gap, 0.52);
}

}  // namespace
}  // namespace simulcap
