// Garment construction (issue 4, "Garments"): every type on three body shapes is an
// edge-manifold with boundary, with the expected boundary loops, at the requested edge
// length, outside the body and within the ease of it, and passes validateClothMesh.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <vector>

#include <Eigen/Eigenvalues>

#include "body/BodyMesh.h"
#include "body/DefaultBody.h"
#include "cloth/ClothModel.h"
#include "garment/Garment.h"

namespace simulcap {
namespace {

const BodyModel& body() {
  static const BodyModel model = makeDefaultBody();
  return model;
}

Eigen::VectorXd shape(int which) {
  Eigen::VectorXd b = Eigen::VectorXd::Zero(body().shapeCount());
  if (which == 1) b[0] = 2.0;  // height +2 sd
  if (which == 2) b[1] = 2.0;  // weight +2 sd
  return b;
}

TriMesh restBody(const Eigen::VectorXd& beta) {
  TriMesh m;
  m.vertices = restBodyVertices(body(), beta);
  m.faces = body().faces;
  return m;
}

/// Every edge in 1 or 2 faces, consistently oriented, and every vertex one fan.
void expectEdgeManifold(const TriMesh& m, const std::string& what) {
  std::map<std::pair<int, int>, int> directed;
  for (const Vec3i& f : m.faces) {
    for (int k = 0; k < 3; ++k) ++directed[{f[k], f[(k + 1) % 3]}];
  }
  int bad = 0;
  for (const auto& [e, c] : directed) {
    if (c != 1) ++bad;  // an edge used twice in the same direction: flipped or non-manifold
  }
  EXPECT_EQ(bad, 0) << what;
  // fans: around each vertex, the faces linked through shared edges form one component
  std::vector<std::vector<int>> around(m.vertexCount());
  for (int f = 0; f < int(m.faceCount()); ++f) {
    for (int k = 0; k < 3; ++k) around[m.faces[f][k]].push_back(f);
  }
  int nonFan = 0;
  for (int v = 0; v < int(m.vertexCount()); ++v) {
    const auto& fs = around[v];
    ASSERT_FALSE(fs.empty()) << what << ": isolated vertex " << v;
    std::vector<int> comp(fs.size());
    for (std::size_t i = 0; i < fs.size(); ++i) comp[i] = int(i);
    auto shares = [&](int a, int b) {
      int common = 0;
      for (int x = 0; x < 3; ++x) {
        for (int y = 0; y < 3; ++y) common += m.faces[a][x] == m.faces[b][y];
      }
      return common >= 2;
    };
    bool changed = true;
    while (changed) {
      changed = false;
      for (std::size_t i = 0; i < fs.size(); ++i) {
        for (std::size_t j = 0; j < fs.size(); ++j) {
          if (comp[j] < comp[i] && shares(fs[i], fs[j])) comp[i] = comp[j], changed = true;
        }
      }
    }
    if (std::set<int>(comp.begin(), comp.end()).size() != 1) ++nonFan;
  }
  EXPECT_EQ(nonFan, 0) << what;
}

struct EdgeStats {
  double mean = 0, min = 1e9, max = 0;
};

EdgeStats edgeStats(const TriMesh& m) {
  EdgeStats s;
  std::set<std::pair<int, int>> seen;
  int n = 0;
  for (const Vec3i& f : m.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = std::min(f[k], f[(k + 1) % 3]), b = std::max(f[k], f[(k + 1) % 3]);
      if (!seen.insert({a, b}).second) continue;
      const double l = (m.vertices[a] - m.vertices[b]).norm();
      s.mean += l, s.min = std::min(s.min, l), s.max = std::max(s.max, l), ++n;
    }
  }
  s.mean /= std::max(n, 1);
  return s;
}

void checkGarment(GarmentType type, int shapeIndex, double edge) {
  const std::string what = std::string(garmentTypeName(type)) + " shape " +
                           std::to_string(shapeIndex) + " edge " + std::to_string(edge);
  GarmentOptions options;
  options.edgeLength = edge;
  const Eigen::VectorXd beta = shape(shapeIndex);
  const TriMesh g = makeGarment(body(), beta, type, options);
  EXPECT_EQ(validateClothMesh(g), "") << what;
  expectEdgeManifold(g, what);
  const auto loops = meshBoundaryLoops(g);
  EXPECT_EQ(int(loops.size()), garmentBoundaryLoopCount(type)) << what;
  const EdgeStats s = edgeStats(g);
  EXPECT_NEAR(s.mean, edge, 0.15 * edge) << what;
  EXPECT_GT(s.min, 0.0) << what;

  const double ease = garmentDefaultEase(type);
  const std::vector<double> d = signedDistanceToClosedMesh(restBody(beta), g.vertices);
  const double minD = *std::min_element(d.begin(), d.end());
  const double maxD = *std::max_element(d.begin(), d.end());
  EXPECT_GT(minD, -0.001) << what << ": a vertex inside the body";
  // normals outward: a small step along the normal moves away from the body
  std::vector<Vec3f> stepped;
  for (std::size_t i = 0; i < g.vertexCount(); ++i) stepped.push_back(g.vertices[i] + 0.002f * g.normals[i]);
  const std::vector<double> ds = signedDistanceToClosedMesh(restBody(beta), stepped);
  int outward = 0;
  for (std::size_t i = 0; i < d.size(); ++i) outward += ds[i] > d[i];
  EXPECT_GT(outward, 0.95 * double(d.size())) << what << ": normals not outward";
  // clean hems: each boundary loop lies close to a plane (RMS distance below 1 cm)
  for (const auto& loop : loops) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int v : loop) c += g.vertices[v].cast<double>();
    c /= double(loop.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int v : loop) {
      const Eigen::Vector3d q = g.vertices[v].cast<double>() - c;
      cov += q * q.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / double(loop.size()));
    EXPECT_LT(std::sqrt(std::max(0.0, eig.eigenvalues()[0])), 0.01) << what << ": ragged hem at " << c.transpose();
    EXPECT_GE(loop.size(), 6u) << what;
  }
  if (type == GarmentType::kSkirt) {
    // the skirt hangs free of the legs: only its waist band follows the body
    const auto& top = *std::max_element(loops.begin(), loops.end(), [&](const auto& a, const auto& b) {
      return g.vertices[a[0]].y() < g.vertices[b[0]].y();
    });
    double topMax = 0;
    for (int v : top) topMax = std::max(topMax, d[v]);
    EXPECT_LT(topMax, ease + 0.015) << what;
    EXPECT_LT(maxD, 0.2) << what;
  } else {
    EXPECT_LT(maxD, ease + 0.01) << what;
  }
  std::printf("%-12s shape %d edge %.3f: %5zu vertices %5zu faces, edges mean %.4f min %.4f "
              "max %.4f, body distance %.4f..%.4f\n",
              garmentTypeName(type), shapeIndex, edge, g.vertexCount(), g.faceCount(), s.mean,
              s.min, s.max, minD, maxD);
}

class GarmentShapes : public ::testing::TestWithParam<int> {};

TEST_P(GarmentShapes, EveryTypeIsAnOpenManifoldAtTwoCentimetres) {
  for (GarmentType t : allGarmentTypes()) checkGarment(t, GetParam(), 0.02);
}

INSTANTIATE_TEST_SUITE_P(Shapes, GarmentShapes, ::testing::Values(0, 1, 2));

TEST(Garment, ThreeCentimetreEdgesOnTheMeanBody) {
  for (GarmentType t : allGarmentTypes()) checkGarment(t, 0, 0.03);
}

TEST(Garment, DeterministicAndRejectsBadInput) {
  const TriMesh a = makeGarment(body(), {}, GarmentType::kTShirt);
  const TriMesh b = makeGarment(body(), {}, GarmentType::kTShirt);
  ASSERT_EQ(a.vertexCount(), b.vertexCount());
  for (std::size_t i = 0; i < a.vertexCount(); ++i) EXPECT_EQ(a.vertices[i], b.vertices[i]);
  EXPECT_THROW(makeGarment(body(), Eigen::VectorXd::Zero(3), GarmentType::kSkirt),
               std::invalid_argument);
  GarmentOptions bad;
  bad.edgeLength = 0;
  EXPECT_THROW(makeGarment(body(), {}, GarmentType::kSkirt, bad), std::invalid_argument);
}

}  // namespace
}  // namespace simulcap
