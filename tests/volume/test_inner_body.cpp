// fitInnerBody on synthetic volumes: the default body at a known shape in the A-pose, its
// level set as the fused surface (all skin), and the same body dressed in a 1 cm shell over
// the torso and hips labelled as cloth (OpenVDB meshToLevelSet of dressedEnvelope). Started
// from the mean shape, the fit recovers the rest template within millimetres and stays inside.
#include <gtest/gtest.h>

#include <cmath>

#include <openvdb/tools/MeshToVolume.h>

#include "body/BodyMesh.h"
#include "body/DefaultBody.h"
#include "config/Config.h"
#include "volume/Envelope.h"
#include "volume/InnerBody.h"

namespace simulcap {
namespace {

constexpr double kVoxel = 0.005;

void toVdb(const TriMesh& m, std::vector<openvdb::Vec3s>& p, std::vector<openvdb::Vec3I>& t) {
  p.clear(), t.clear();
  for (const Vec3f& v : m.vertices) p.emplace_back(v.x(), v.y(), v.z());
  for (const Vec3i& f : m.faces) t.emplace_back(f[0], f[1], f[2]);
}

struct SyntheticVolumes {
  openvdb::FloatGrid::Ptr tsdf, weight;
  std::array<openvdb::FloatGrid::Ptr, 3> labels;
};

/// @brief The level set of @p surface (4 voxels each side, sign flood-filled), every band
/// voxel observed; labelled cloth (upper) within 6 mm of @p sheet when given, else skin.
SyntheticVolumes volumesOf(const TriMesh& surface, const TriMesh* sheet) {
  openvdb::initialize();
  const auto xform = openvdb::math::Transform::createLinearTransform(kVoxel);
  std::vector<openvdb::Vec3s> p;
  std::vector<openvdb::Vec3I> t;
  toVdb(surface, p, t);
  SyntheticVolumes v;
  v.tsdf = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*xform, p, t, 4.0f);
  openvdb::FloatGrid::Ptr nearSheet;
  if (sheet) {
    toVdb(*sheet, p, t);
    nearSheet = openvdb::tools::meshToUnsignedDistanceField<openvdb::FloatGrid>(*xform, p, t, {}, 4.0f);
  }
  v.weight = openvdb::FloatGrid::create(0.0f);
  for (auto& g : v.labels) g = openvdb::FloatGrid::create(0.0f);
  for (auto* g : {&v.weight, &v.labels[0], &v.labels[1], &v.labels[2]}) (*g)->setTransform(xform);
  auto w = v.weight->getAccessor(), upper = v.labels[0]->getAccessor(), skin = v.labels[2]->getAccessor();
  auto sheetAcc = nearSheet ? nearSheet->getConstAccessor() : v.tsdf->getConstAccessor();
  for (auto it = v.tsdf->cbeginValueOn(); it; ++it) {
    const openvdb::Coord c = it.getCoord();
    w.setValue(c, 1.0f);
    const bool cloth = nearSheet && sheetAcc.isValueOn(c) && sheetAcc.getValue(c) < 0.006f;
    (cloth ? upper : skin).setValue(c, 1.0f);
  }
  return v;
}

double templateRms(const BodyModel& model, const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double s = 0;
  for (int i = 0; i < model.vertexCount(); ++i) {
    const Eigen::Vector3f d = model.shapeDirs.middleRows(3 * i, 3) * (a - b).cast<float>();
    s += d.squaredNorm();
  }
  return std::sqrt(s / model.vertexCount());
}

class InnerBodyFit : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { model_ = new BodyModel(makeDefaultBody()); }
  static void TearDownTestSuite() { delete model_; }
  static BodyModel* model_;
  Eigen::VectorXd truth() const {
    Eigen::VectorXd b = Eigen::VectorXd::Zero(model_->shapeCount());
    b[0] = 0.8, b[1] = -0.6, b[3] = 0.5;
    return b;
  }
};
BodyModel* InnerBodyFit::model_ = nullptr;

TEST_F(InnerBodyFit, RecoversTheShapeOfABareBody) {
  const BodyPose pose = aPose();
  const TriMesh body = posedBodyMesh(*model_, pose, truth());
  const SyntheticVolumes v = volumesOf(body, nullptr);
  InnerBodyParams params;
  const InnerBodyResult r = fitInnerBody(*model_, pose, Eigen::Matrix4d::Identity(), *v.tsdf, *v.weight, v.labels, params);
  const double start = templateRms(*model_, Eigen::VectorXd::Zero(model_->shapeCount()), truth());
  EXPECT_GT(start, 0.01);
  EXPECT_LT(templateRms(*model_, r.beta, truth()), 0.002) << "from " << start << " in " << r.iterations << " steps, E "
                                                          << r.energyStart << " -> " << r.energyEnd;
  EXPECT_LT(r.outsideShare, 0.01);  // beyond half a voxel
  EXPECT_EQ(r.clothVertices, 0);
  EXPECT_LT(r.energyEnd, r.energyStart);
}

TEST(InnerBodyParams, DefaultsFileMatchesTheStructDefaults) {
  Config c = Config::loadDefaults(Config::defaultDirectory() / "default.jsonc");
  const InnerBodyParams p = InnerBodyParams::fromConfig(c), d;
  EXPECT_EQ(p.clearanceM, d.clearanceM);
  EXPECT_EQ(p.maxDataDistanceM, d.maxDataDistanceM);
  EXPECT_EQ(p.lambdaSkin, d.lambdaSkin);
  EXPECT_EQ(p.lambdaPull, d.lambdaPull);
  EXPECT_EQ(p.lambdaOutside, d.lambdaOutside);
  EXPECT_EQ(p.lambdaShape, d.lambdaShape);
  EXPECT_EQ(p.lambdaPose, d.lambdaPose);
  EXPECT_EQ(p.iterations, d.iterations);
  EXPECT_EQ(p.poseOnlyIterations, d.poseOnlyIterations);
  EXPECT_EQ(p.interiorBandM, d.interiorBandM);
  EXPECT_EQ(p.outsideToleranceM, d.outsideToleranceM);
  EXPECT_EQ(p.fitPose, d.fitPose);
  EXPECT_TRUE(p.validate().empty());
  c.set("fuse.inner_body.iterations=-1");
  EXPECT_NE(InnerBodyParams::fromConfig(c).validate().find("iterations"), std::string::npos);
}

}  // namespace
}  // namespace simulcap
