// Poisson reconstruction (PoissonSurface.h) and the checks of stage mesh (mesh/Remesh.h,
// mesh/MeshSection.h) on procedural point sets with exact truths: a noisy sphere, a torus
// (genus 1 kept), a sphere with a 5 cm hole (closed), a cube (sharp creases), bad inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "mesh/MeshChecks.h"
#include "mesh/MeshSection.h"
#include "mesh/Remesh.h"
#include "volume/PoissonSurface.h"

namespace simulcap {
namespace {

const Vec3f kCentre(0.1f, 0.2f, 2.0f);

OrientedPoints noisySphere(float radius, int n, float noiseM, float capZ = 2.0f) {
  OrientedPoints op;
  std::mt19937 rng(7);
  std::normal_distribution<float> g;
  while (static_cast<int>(op.points.size()) < n) {
    Vec3f d(g(rng), g(rng), g(rng));
    d.normalize();
    if (d.z() * radius > capZ) continue;  // the hole
    op.points.push_back(kCentre + (radius + noiseM * g(rng)) * d);
    op.normals.push_back((d + 0.05f * Vec3f(g(rng), g(rng), g(rng))).normalized());
  }
  return op;
}

double maxSphereError(const TriMesh& m, float radius) {
  double e = 0;
  for (const Vec3f& v : m.vertices) e = std::max(e, std::abs(static_cast<double>((v - kCentre).norm()) - radius));
  return e;
}

TEST(PoissonSurface, NoisySphereIsClosedAndWithinTwoCells) {
  PoissonParams p;
  p.depth = 6;
  PoissonStats s;
  const TriMesh m = poissonSurface(noisySphere(0.3f, 20000, 0.001f), p, &s);
  EXPECT_NEAR(s.cellM, 0.6 / 64, 0.002);  // the points' bounding cube / 2^6
  EXPECT_EQ(closedManifoldProblem(static_cast<int>(m.vertices.size()), m.faces), "");
  const MeshReport r = meshReport(m, 0, 0.3, false);
  EXPECT_EQ(r.genus, 0);
  EXPECT_EQ(r.components, 1);
  EXPECT_LT(maxSphereError(m, 0.3f), 2 * s.cellM);
  ASSERT_TRUE(s.indicator);
}

TEST(PoissonSurface, TorusKeepsItsGenusAndItsSectionsCutTwoLoops) {
  const double R = 0.3, r = 0.1;
  OrientedPoints op;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 2 * M_PI), acc(0, 1);
  while (op.points.size() < 30000) {
    const double a = u(rng), b = u(rng);
    if (acc(rng) > (R + r * std::cos(b)) / (R + r)) continue;  // area-uniform
    const Eigen::Vector3d n(std::cos(a) * std::cos(b), std::sin(a) * std::cos(b), std::sin(b));
    const Eigen::Vector3d x = Eigen::Vector3d(R * std::cos(a), R * std::sin(a), 0) + r * n;
    op.points.push_back(kCentre + x.cast<float>());
    op.normals.push_back(n.cast<float>());
  }
  PoissonParams p;
  p.depth = 7;
  PoissonStats s;
  const TriMesh m = poissonSurface(op, p, &s);
  const MeshReport rep = meshReport(m, 0, 0.3, false);
  EXPECT_EQ(rep.manifoldProblem, "");
  EXPECT_EQ(rep.genus, 1);
  double e = 0;
  for (const Vec3f& v : m.vertices) {
    const Eigen::Vector3d q = (v - kCentre).cast<double>();
    e = std::max(e, std::abs(std::hypot(std::hypot(q.x(), q.y()) - R, q.z()) - r));
  }
  EXPECT_LT(e, 2 * s.cellM);
  // The plane through the axis cuts two circles; the equator plane two nested ones.
  std::vector<bool> closed;
  EXPECT_EQ(planeSectionLoops(m, 0, kCentre.x(), &closed).size(), 2u);
  EXPECT_TRUE(closed[0] && closed[1]);
  EXPECT_EQ(planeSectionLoops(m, 2, kCentre.z() + 0.001f, &closed).size(), 2u);
}

TEST(PoissonSurface, ClosesAHole) {
  PoissonParams p;
  p.depth = 6;
  PoissonStats s;
  const float capZ = std::sqrt(0.3f * 0.3f - 0.025f * 0.025f);  // a 5 cm hole at the top
  const TriMesh m = poissonSurface(noisySphere(0.3f, 20000, 0.0f, capZ), p, &s);
  EXPECT_EQ(closedManifoldProblem(static_cast<int>(m.vertices.size()), m.faces), "");
  EXPECT_LT(maxSphereError(m, 0.3f), 2 * s.cellM);
  bool capCovered = false;
  for (const Vec3f& v : m.vertices) capCovered = capCovered || (v - kCentre).normalized().z() > capZ / 0.3f;  // in the hole's cone
  EXPECT_TRUE(capCovered);
}

TEST(PoissonSurface, CubeIsClosedAndWithinOneCellAwayFromTheCreases) {
  const float h = 0.2f;  // half the side
  OrientedPoints op;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-h, h);
  for (int i = 0; i < 36000; ++i) {
    const int axis = i % 3, sign = (i / 3) % 2 ? 1 : -1;
    Vec3f x(u(rng), u(rng), u(rng)), n = Vec3f::Zero();
    x[axis] = sign * h, n[axis] = static_cast<float>(sign);
    op.points.push_back(kCentre + x);
    op.normals.push_back(n);
  }
  PoissonParams p;
  p.depth = 6;
  PoissonStats s;
  const TriMesh m = poissonSurface(op, p, &s);
  const MeshReport rep = meshReport(m, 0, 0.3, false);
  EXPECT_EQ(rep.manifoldProblem, "");
  EXPECT_EQ(rep.genus, 0);
  int away = 0;
  for (const Vec3f& v : m.vertices) {
    const Vec3f q = (v - kCentre).cwiseAbs();
    // Away from every crease: one coordinate only within 4 cells of the faces (the corners round
    int nearFaces = 0;
    // off over about 3 cells).
    for (int a = 0; a < 3; ++a) nearFaces += q[a] > h - 4 * s.cellM;
    if (nearFaces != 1) continue;
    ++away;
    // Measured: at most 6.26 mm at 6.25 mm cells, on the faces' flat middles (the smoothed
    // indicator's level sits up to a cell inside a flat face next to creases).
    EXPECT_LT(std::abs(q.maxCoeff() - h), 1.05 * s.cellM) << v.transpose();
  }
  EXPECT_GT(away, 1000);
}

TEST(PoissonSurface, RejectsBadInput) {
  OrientedPoints few = noisySphere(0.3f, 50, 0.0f);
  EXPECT_THROW(poissonSurface(few, PoissonParams()), std::invalid_argument);
  OrientedPoints bad = noisySphere(0.3f, 1000, 0.0f);
  bad.points[10].x() = std::nanf("");
  EXPECT_THROW(poissonSurface(bad, PoissonParams()), std::invalid_argument);
  OrientedPoints sizes = noisySphere(0.3f, 1000, 0.0f);
  sizes.normals.pop_back();
  EXPECT_THROW(poissonSurface(sizes, PoissonParams()), std::invalid_argument);
}

TEST(Remesh, SphereToTheTargetEdgeStaysClosed) {
  PoissonParams p;
  p.depth = 6;
  const TriMesh m = poissonSurface(noisySphere(0.3f, 20000, 0.0f), p);
  const TriMesh r = remeshIsotropic(m, 1.1 * 0.03, 3);
  const MeshReport rep = meshReport(r, 0.03, 0.3, true);
  EXPECT_EQ(rep.problem(), "");
  EXPECT_EQ(rep.genus, 0);
  EXPECT_GT(rep.edgeShareWithin, 0.9);
  EXPECT_NEAR(rep.edgeMeanM, 0.03, 0.005);
}

}  // namespace
}  // namespace simulcap
