// The tiny synthetic preset against its own ground truth: generated once per ctest run
// (the synth-tiny fixture, tests/support/SynthFixture.h) and shared by every test here.

#include <nlohmann/json.hpp>

#include <Eigen/LU>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "CliTest.h"
#include "SynthChecks.h"
#include "SynthFixture.h"
#include "cloth/ClothModel.h"
#include "garment/Garment.h"
#include "eval/PointToMesh.h"
#include "io/PlyIO.h"
#include "io/RgbdSequence.h"
#include "render/Rasterizer.h"

namespace simulcap::test {
namespace {

/// Runs a stage on the shared sequence (no folder of its own needed).
int runStage(const std::string& stage, const std::vector<std::string>& args) {
  std::string cmd = "'" + std::string(SIMULCAP_BIN_DIR) + "/simulcap-" + stage + "'";
  for (const auto& a : args) cmd += " '" + a + "'";
  cmd += " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

class SynthTiny : public SynthSequenceTest<kSynthTiny> {};

TEST_F(SynthTiny, PassesTheReaderValidationWithRangesReferenceAndGroundTruth) {
  const RgbdSequence seq = RgbdSequence::open(dir());
  EXPECT_NO_THROW(seq.validateFull());
  EXPECT_GE(seq.frameCount(), 24);
  ASSERT_TRUE(seq.turnaround().has_value());
  ASSERT_TRUE(seq.performance().has_value());
  EXPECT_EQ(seq.turnaround()->first, 0);
  EXPECT_EQ(seq.performance()->end, seq.frameCount());
  ASSERT_EQ(seq.references().size(), 1u);
  EXPECT_EQ(seq.references()[0].name(), "back");
  EXPECT_TRUE(seq.groundTruth().joints);
  EXPECT_TRUE(seq.groundTruth().meshes);
  EXPECT_TRUE(seq.groundTruth().labels);
  EXPECT_EQ(static_cast<int>(seq.gtJoints().size()), seq.frameCount());
  for (const char* f : {"gt/joints.json", "gt/canonical/body.ply", "gt/canonical/upper.ply",
                        "gt/canonical/lower.ply", "gt/canonical/all.ply", "gt/canonical/outer.ply", "gt/body/model.body",
                        "gt/body/poses.json", "gt/body/info.json", "preview.png", "stage.json"}) {
    EXPECT_TRUE(fs::is_regular_file(dir() / f)) << f;
  }
  // inspect accepts it too (the same validation, from the command line).
  EXPECT_EQ(runStage("inspect", {dir().string()}), 0);
}

TEST_F(SynthTiny, GroundTruthMeshesReproduceTheCleanDepthAndLabels) {
  const RgbdSequence seq = RgbdSequence::open(dir());
  const PinholeCamera& cam = seq.camera().intrinsics;
  Rasterizer r(cam);
  for (int i : {0, seq.frameCount() / 2, seq.frameCount() - 1}) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d", i);
    const TriMesh body = readPly(dir() / "gt/mesh" / name / "body.ply");
    const TriMesh upper = readPly(dir() / "gt/mesh" / name / "upper.ply");
    const TriMesh lower = readPly(dir() / "gt/mesh" / name / "lower.ply");
    r.clear();
    RasterOptions closed;
    closed.cull_back_faces = true;
    r.setOptions(closed);
    r.draw(body, 3);
    r.setOptions(RasterOptions{});
    r.draw(upper, 1);
    r.draw(lower, 2);
    const RasterBuffers& buf = r.buffers();
    const cv::Mat depth = cv::imread((dir() / "gt/depth" / (std::string(name) + ".png")).string(),
                                     cv::IMREAD_UNCHANGED);
    const cv::Mat labels = seq.readGtLabels(i);
    long subject = 0, mismatched = 0, depthOff = 0;
    for (int y = 0; y < cam.height; ++y) {
      for (int x = 0; x < cam.width; ++x) {
        const int layer = buf.layer_id[buf.index(x, y)];
        const int written = labels.at<std::uint8_t>(y, x);
        if (layer < 0) {
          mismatched += written != 0 ? 1 : 0;
          continue;
        }
        ++subject;
        mismatched += written != layer ? 1 : 0;
        const double z = buf.depth[buf.index(x, y)] * 1000.0;
        depthOff += std::abs(z - depth.at<std::uint16_t>(y, x)) > 1.0 ? 1 : 0;
      }
    }
    EXPECT_GT(subject, 10000) << "frame " << i;
    EXPECT_EQ(mismatched, 0) << "frame " << i;
    EXPECT_EQ(depthOff, 0) << "frame " << i;
  }
}

TEST_F(SynthTiny, BothCamerasSeeTheSameGroundTruthThroughTheirTransform) {
  const RgbdSequence seq = RgbdSequence::open(dir());
  const CameraInfo& back = seq.reference("back").camera();
  ASSERT_TRUE(back.T_main_from_cam.has_value());
  const Eigen::Matrix4d Tmb = *back.T_main_from_cam;
  const Eigen::Matrix4f backFromMain = Tmb.inverse().cast<float>();
  const int i = seq.frameCount() / 2;
  char name[32];
  std::snprintf(name, sizeof name, "%06d", i);
  TriMesh all;
  for (const char* part : {"body", "upper", "lower"}) {
    appendMesh(all, readPly(dir() / "gt/mesh" / name / (std::string(part) + ".ply")));
  }
  // Back-camera pixels of the subject (the GT meshes rendered through the back camera),
  // lifted from the written clean back depth into main coordinates, lie on the GT meshes.
  Rasterizer r(back.intrinsics);
  r.draw(all, backFromMain, 0);
  const RasterBuffers& buf = r.buffers();
  auto layerAt = [&](int x, int y) { return buf.layer_id[buf.index(x, y)]; };
  const cv::Mat depth =
      cv::imread((dir() / "gt/reference/back/depth" / (std::string(name) + ".png")).string(),
                 cv::IMREAD_UNCHANGED);
  const PointToMesh onMesh(all);
  const PinholeCamera& c = back.intrinsics;
  int checked = 0, far = 0;
  for (int y = 2; y < c.height - 2; y += 3) {
    for (int x = 2; x < c.width - 2; x += 3) {
      if (layerAt(x, y) < 0) continue;
      // Skip silhouette pixels (a neighbour off the subject): their depth is the edge's.
      bool edge = false;
      for (int d = -2; d <= 2 && !edge; ++d) edge = layerAt(x + d, y) < 0 || layerAt(x, y + d) < 0;
      if (edge) continue;
      const double z = depth.at<std::uint16_t>(y, x) / back.depthScale;
      const Eigen::Vector3d p((x - c.cx) / c.fx * z, (y - c.cy) / c.fy * z, z);
      const Eigen::Vector3d q = Tmb.topLeftCorner<3, 3>() * p + Tmb.topRightCorner<3, 1>();
      ++checked;
      far += onMesh.distance(q.cast<float>()) > 0.002f ? 1 : 0;
    }
  }
  EXPECT_GT(checked, 1000);
  EXPECT_LT(far, checked / 100) << far << " of " << checked << " points farther than 2 mm";
}

TEST_F(SynthTiny, GarmentsAreManifoldAndOutsideTheBodyInEveryFrame) {
  const RgbdSequence seq = RgbdSequence::open(dir());
  for (int i = 0; i < seq.frameCount(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d", i);
    const TriMesh body = readPly(dir() / "gt/mesh" / name / "body.ply");
    for (const char* part : {"upper", "lower"}) {
      const TriMesh g = readPly(dir() / "gt/mesh" / name / (std::string(part) + ".ply"));
      EXPECT_EQ(validateClothMesh(g), "") << "frame " << i << " " << part;
      EXPECT_FALSE(meshBoundaryLoops(g).empty());
      const std::vector<double> d = signedDistanceToClosedMesh(body, g.vertices);
      const double worst = *std::min_element(d.begin(), d.end());
      const long deep = std::count_if(d.begin(), d.end(), [](double x) { return x < -0.005; });
      EXPECT_GT(worst, -0.005) << "frame " << i << " " << part << ": " << deep << " of "
                               << d.size() << " vertices deeper than 5 mm, the deepest "
                               << -worst * 1000 << " mm inside the body";
    }
  }
}

TEST_F(SynthTiny, NoiseFollowsTheSensorModelOnTheSubject) {
  // Written (noisy) depth against the clean ground truth on subject pixels: the spread
  // grows with distance as sigma(z) does (~8 mm at 2.3 m), far below a centimetre-level
  // error of the geometry.
  const RgbdSequence seq = RgbdSequence::open(dir());
  const int i = 0;
  const cv::Mat noisy = seq.readDepth(i);
  const cv::Mat clean =
      cv::imread((dir() / "gt/depth/000000.png").string(), cv::IMREAD_UNCHANGED);
  const cv::Mat labels = seq.readGtLabels(i);
  double sum = 0.0, sum2 = 0.0;
  long n = 0;
  for (int y = 0; y < noisy.rows; ++y) {
    for (int x = 0; x < noisy.cols; ++x) {
      const int a = noisy.at<std::uint16_t>(y, x), b = clean.at<std::uint16_t>(y, x);
      if (labels.at<std::uint8_t>(y, x) == 0 || a == 0 || b == 0) continue;
      const double d = a - b;
      if (std::abs(d) > 100) continue;  // lateral edge noise (a pixel of another surface)
      sum += d, sum2 += d * d, ++n;
    }
  }
  ASSERT_GT(n, 5000);
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_LT(std::abs(mean), 1.0);
  EXPECT_GT(sd, 4.0);
  EXPECT_LT(sd, 16.0);
}

TEST_F(SynthTiny, TurnsAroundWithTheTrouserLegsApart) {
  // The subject turns in an A-pose with open legs (synth.leg_abduction_deg, 14 degrees):
  // the trouser legs at least 5 cm apart from mid-thigh down in every turn-around frame;
  // the performance starts from the plain A-pose, so the legs close during the blend.
  const RgbdSequence seq = RgbdSequence::open(dir());
  const int turn = seq.turnaround()->end;
  double narrowest = 1e9;
  for (int i = 0; i < turn; i += 3) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d", i);
    const double gap = trouserLegGap(readPly(dir() / "gt/mesh" / name / "lower.ply"),
                                     seq.gtJoints()[i]);
    narrowest = std::min(narrowest, gap);
    EXPECT_GT(gap, 0.05) << "frame " << i;
  }
  std::printf("[ legs     ] narrowest trouser-leg gap below mid-thigh in the turn-around: %.1f mm\n",
              1000 * narrowest);
  // The ankles: 2 L sin(14 deg), about 40 cm, farther apart than the hips.
  const auto& j = seq.gtJoints()[0];
  EXPECT_GT((j[kLeftAnkle] - j[kRightAnkle]).norm(), (j[kLeftHip] - j[kRightHip]).norm() + 0.3);
}

}  // namespace
}  // namespace simulcap::test
