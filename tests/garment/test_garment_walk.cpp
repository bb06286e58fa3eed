// The cloth benchmark's scene as a correctness test: a T-shirt and trousers (2 cm, the
// paper's constants) dressed on the default body and simulated through CMU walk 02_01
// (86 frames at 30 fps) with body collision. After every frame no cloth vertex may lie
// deeper than 2 mm inside the body, except where two body parts are closer than twice the
// collision thickness or intersect (an arm against or, skinned, into the torso; the thighs
// against each other): there no position keeps the thickness from both, and such vertices
// are counted, not failed.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <tbb/task_arena.h>

#include "Expect.h"
#include "GarmentWalkScene.h"
#include "garment/Garment.h"

namespace simulcap {
namespace {

/// Nearest point of each of @p parts body parts to @p p (and its distance).
struct PartPoint {
  float d = std::numeric_limits<float>::max();
  Vec3f q = Vec3f::Zero();
};
std::vector<PartPoint> nearestPerPart(const Vec3f& p, const std::vector<Vec3f>& body,
                                      const std::vector<Vec3i>& faces,
                                      const std::vector<int>& part, int parts) {
  std::vector<PartPoint> out(parts);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    Vec3f b;
    const Vec3f q = closestPointOnTriangle(p, body[faces[f][0]], body[faces[f][1]], body[faces[f][2]], b);
    const float d = (q - p).norm();
    if (d < out[part[f]].d) out[part[f]] = {d, q};
  }
  return out;
}

/// Generalized winding number of body part @p which at @p p (Jacobson et al. 2013: the
/// solid angles of its faces over 4 pi, Van Oosterom and Strackee 1983): about 1 inside the
/// part, 0 outside, robust to the open cut where the part meets the next.
double partWinding(const Vec3f& p, const std::vector<Vec3f>& body, const std::vector<Vec3i>& faces,
                   const std::vector<int>& part, int which) {
  double sum = 0.0;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (part[f] != which) continue;
    const Eigen::Vector3d a = (body[faces[f][0]] - p).cast<double>();
    const Eigen::Vector3d b = (body[faces[f][1]] - p).cast<double>();
    const Eigen::Vector3d c = (body[faces[f][2]] - p).cast<double>();
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double det = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    sum += 2.0 * std::atan2(det, den);
  }
  return sum / (4.0 * 3.14159265358979323846);
}

/// Whether two body parts come closer than @p gap near @p p: the nearest point of one of
/// the two nearest parts is within @p gap of the other part, or lies inside it (the
/// skinning pushes a limb into the torso: the parts intersect there).
bool twoPartsCloserThan(const Vec3f& p, float gap, const std::vector<Vec3f>& body,
                        const std::vector<Vec3i>& faces, const std::vector<int>& part) {
  std::vector<PartPoint> n = nearestPerPart(p, body, faces, part, 5);
  int a = 0, b = 1;
  if (n[b].d < n[a].d) std::swap(a, b);
  for (int k = 2; k < 5; ++k) {
    if (n[k].d < n[a].d) b = a, a = k;
    else if (n[k].d < n[b].d) b = k;
  }
  if (n[b].d == std::numeric_limits<float>::max()) return false;
  return nearestPerPart(n[a].q, body, faces, part, 5)[b].d < gap ||
         nearestPerPart(n[b].q, body, faces, part, 5)[a].d < gap ||
         partWinding(n[a].q, body, faces, part, b) > 0.5 ||
         partWinding(n[b].q, body, faces, part, a) > 0.5;
}

TEST(GarmentWalk, NoClothVertexEndsAFrameDeeperThanTwoMillimetresInsideTheBody) {
  const bench::GarmentWalkScene& sc = bench::garmentWalkScene();
  bench::DressedWalk walk = bench::dressedWalk(sc);
  const std::vector<int> parts = bodyCollisionParts(sc.body);
  const float thick = walk.collider.params().thickness;
  TriMesh body;
  body.faces = sc.body.faces;
  long deep = 0, pinched = 0, multi = 0;
  double worst = 0.0;
  const int n = static_cast<int>(sc.bodyFrames.size());
  for (int frame = 1; frame < n; ++frame) {
    walk.collider.setBodyPositions(sc.bodyFrames[frame]);
    walk.solver.advanceFrame(walk.collider);
    multi += walk.collider.multiContactCount();
    body.vertices = sc.bodyFrames[frame];
    const std::vector<Vec3f> x = walk.solver.positions();
    const std::vector<double> d = signedDistanceToClosedMesh(body, x);
    for (std::size_t i = 0; i < x.size(); ++i) {
      ASSERT_TRUE(x[i].allFinite()) << "frame " << frame << " vertex " << i;
      if (d[i] >= -0.002) continue;
      if (twoPartsCloserThan(x[i], 2.0f * thick, body.vertices, body.faces, parts)) {
        ++pinched;  // two parts closer than twice the thickness around this vertex
        continue;
      }
      ++deep;
      worst = std::min(worst, d[i]);
      if (deep <= 10)
        ADD_FAILURE() << "frame " << frame << " vertex " << i << ": " << -1000 * d[i]
                      << " mm inside the body";
    }
  }
  std::printf("[ walk     ] %d frames: %ld vertex-frames deeper than 2 mm (worst %.1f mm), %ld "
              "excluded between two parts, %.0f vertices with two contacts per frame\n",
              n - 1, deep, -1000 * worst, pinched, static_cast<double>(multi) / (n - 1));
  EXPECT_EQ(deep, 0);
  EXPECT_GT(multi, 0);
}

TEST(GarmentWalk, OneAndTwoThreadsGiveIdenticalResults) {
  // The whole collider on a moving, five-part body (grid built in chunks, walks,
  // discovery, re-searches and re-walks inside the vertex pass): bit for bit the same.
  const bench::GarmentWalkScene& sc = bench::garmentWalkScene();
  auto run = [&](int threads) {
    tbb::task_arena arena(threads);
    std::vector<Vec3f> out;
    long rewalks = 0;
    arena.execute([&] {
      bench::DressedWalk walk = bench::dressedWalk(sc);
      for (int frame = 1; frame <= 12; ++frame) {
        walk.collider.setBodyPositions(sc.bodyFrames[frame]);
        walk.solver.advanceFrame(walk.collider);
        rewalks += walk.collider.rewalksLastFrame();
      }
      out = walk.solver.positions();
    });
    EXPECT_GT(rewalks, 0);  // the in-step paths ran
    return out;
  };
  test::expectBitIdentical(run(1), run(2));
}

}  // namespace
}  // namespace simulcap
