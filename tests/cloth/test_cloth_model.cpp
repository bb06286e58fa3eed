// One-time setup of the cloth (libcore/cloth/ClothModel.h, ClothParams.h): springs,
// hinges and signed rest angles from a mesh, areal masses, the force-entry layout, the
// rejection of meshes that cannot be simulated, and the config reader.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "base/Error.h"
#include "cloth/ClothForces.h"
#include "cloth/BodyCollision.h"
#include "cloth/ClothCcd.h"
#include "cloth/ClothModel.h"
#include "cloth/ClothParams.h"
#include "cloth/ClothShapes.h"
#include "config/Config.h"
#include "mesh/TriMesh.h"

namespace simulcap {
namespace {

Config defaultConfig() {
  return Config::loadDefaults(std::filesystem::path(SIMULCAP_SOURCE_DIR) / "configs" /
                              "default.jsonc");
}

/// Runs f, expects InputError whose message contains every one of @p parts.
template <class F>
void expectRejected(F&& f, std::initializer_list<const char*> parts) {
  try {
    f();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    for (const char* p : parts) EXPECT_NE(what.find(p), std::string::npos) << what;
  }
}

TEST(ClothModel, GridSpringsHingesAndEntries) {
  const int nu = 5, nv = 4;
  const TriMesh mesh = makeClothGrid(nu, nv, 0.02f);
  const ClothModel m = ClothModel::fromMesh(mesh, 2.0);
  // Edges: horizontal nu (nv+1), vertical (nu+1) nv, one diagonal per square.
  const int edges = nu * (nv + 1) + (nu + 1) * nv + nu * nv;
  const int boundary = 2 * (nu + nv);
  EXPECT_EQ(m.vertexCount(), (nu + 1) * (nv + 1));
  EXPECT_EQ(m.stretchSprings().size(), edges);
  EXPECT_EQ(m.torsionSprings().size(), edges - boundary);
  const StretchSprings& s = m.stretchSprings();
  for (int e = 0; e < s.size(); ++e) {
    EXPECT_LT(s.v0[e], s.v1[e]);
    EXPECT_NEAR(s.restLength[e], (mesh.vertices[s.v1[e]] - mesh.vertices[s.v0[e]]).norm(), 1e-7f);
  }
  const TorsionSprings& t = m.torsionSprings();
  for (int h = 0; h < t.size(); ++h) {
    EXPECT_FLOAT_EQ(t.restAngle[h], 0.0f);  // flat sheet
    ASSERT_GE(t.edgeSpring[h], 0);          // every hinge edge carries its spring
    EXPECT_EQ(std::min(s.v0[t.edgeSpring[h]], s.v1[t.edgeSpring[h]]), std::min(t.v0[h], t.v1[h]));
    EXPECT_FLOAT_EQ(t.edgeStretch[h], 1.0f);
  }
  // The free springs are exactly the boundary edges.
  const ClothIncidence& inc = m.incidence();
  EXPECT_EQ(static_cast<int>(inc.freeSprings.size()), boundary);
  // Every entry is written by exactly one (element, vertex) pair, inside that vertex's row.
  std::vector<int> writes(inc.entryCount(), 0);
  auto check = [&](int entry, int vertex) {
    ASSERT_GE(entry, inc.rowBegin[vertex]);
    ASSERT_LT(entry, inc.rowBegin[vertex + 1]);
    ++writes[entry];
  };
  for (std::size_t q = 0; q < inc.freeSprings.size(); ++q) {
    check(inc.freeSpringEntry[2 * q], s.v0[inc.freeSprings[q]]);
    check(inc.freeSpringEntry[2 * q + 1], s.v1[inc.freeSprings[q]]);
  }
  for (int h = 0; h < t.size(); ++h) {
    const int v[4] = {t.v0[h], t.v1[h], t.v2[h], t.v3[h]};
    for (int j = 0; j < 4; ++j) check(inc.hingeEntry[j * t.size() + h], v[j]);
  }
  EXPECT_TRUE(std::all_of(writes.begin(), writes.end(), [](int w) { return w == 1; }));
}

TEST(ClothModel, HingeWingsFollowTheFaceOrientation) {
  // Two triangles (0, 1, 2) and (1, 0, 3): the hinge is edge 0 -> 1 with wing 2 first.
  TriMesh mesh;
  mesh.vertices = {Vec3f(0, 0, 0), Vec3f(0.02f, 0, 0), Vec3f(0.01f, 0.017f, 0),
                   Vec3f(0.01f, -0.017f, -0.005f)};
  mesh.faces = {Vec3i(0, 1, 2), Vec3i(1, 0, 3)};
  const ClothModel m = ClothModel::fromMesh(mesh, 2.0);
  ASSERT_EQ(m.torsionSprings().size(), 1);
  const TorsionSprings& t = m.torsionSprings();
  EXPECT_EQ(t.v0[0], 0);
  EXPECT_EQ(t.v1[0], 1);
  EXPECT_EQ(t.v2[0], 2);
  EXPECT_EQ(t.v3[0], 3);
  EXPECT_GT(t.restAngle[0], 0.0f);  // wing 3 bends away from the normals' side: convex
}

TEST(ClothModel, RestAnglesAreSigned) {
  // A UV sphere with outward faces is convex: every rest angle is >= 0 (its quads are
  // planar, so their diagonals are flat, the ring and meridian edges positive).
  const ClothModel sphere = ClothModel::fromMesh(makeUvSphere(Vec3f::Zero(), 0.2f, 12, 16), 2.0);
  float maxAngle = 0.0f;
  for (float a : sphere.torsionSprings().restAngle) {
    EXPECT_GT(a, -1e-5f);
    maxAngle = std::max(maxAngle, a);
  }
  EXPECT_GT(maxAngle, 0.2f);
  // A zigzag-triangulated tube has both signs: its ring chords lie inside the cylinder
  // (concave, < 0) and its slanted edges are convex (> 0). Flipping every face negates
  // every angle; an unsigned acos would see no difference.
  const TriMesh tube = makeClothTube(0.1f, 0.2f, 0.02f);
  ASSERT_EQ(validateClothMesh(tube), "");
  TriMesh flipped = tube;
  for (Vec3i& f : flipped.faces) std::swap(f[1], f[2]);
  const ClothModel a = ClothModel::fromMesh(tube, 2.0), b = ClothModel::fromMesh(flipped, 2.0);
  ASSERT_EQ(a.torsionSprings().size(), b.torsionSprings().size());
  int positive = 0, negative = 0;
  for (int h = 0; h < a.torsionSprings().size(); ++h) {
    // Same hinge order (edges sorted), the opposite sign.
    EXPECT_NEAR(a.torsionSprings().restAngle[h], -b.torsionSprings().restAngle[h], 1e-6f);
    positive += a.torsionSprings().restAngle[h] > 1e-3f;
    negative += a.torsionSprings().restAngle[h] < -1e-3f;
  }
  EXPECT_GT(positive, 0);
  EXPECT_GT(negative, 0);
}

TEST(ClothModel, ArealMassGivesTheReferenceMassAtTheReferenceEdge) {
  ClothParams p;  // the paper's 0.001 kg per vertex at 2 cm
  EXPECT_NEAR(p.arealDensity(), 0.001 / (std::sqrt(3.0) / 2 * 0.0004), 1e-6);
  const TriMesh lattice = makeClothLattice(10, 10, p.referenceEdgeM);
  const ClothModel m = ClothModel::fromMesh(lattice, p.arealDensity());
  // Interior vertex (5, 5): six equilateral triangles around it.
  EXPECT_NEAR(m.masses()[5 * 11 + 5], p.vertexMassKg, 1e-9);
  double area = 0.0;
  for (const Vec3i& f : lattice.faces) {
    area += 0.5 * (lattice.vertices[f[1]] - lattice.vertices[f[0]])
                      .cross(lattice.vertices[f[2]] - lattice.vertices[f[0]])
                      .norm();
  }
  EXPECT_NEAR(m.totalMass(), p.arealDensity() * area, 1e-7);
  // Half the edge: a quarter of the mass per vertex, the same total (the same cloth).
  const ClothModel fine = ClothModel::fromMesh(makeClothLattice(20, 20, 0.01f), p.arealDensity());
  EXPECT_NEAR(fine.masses()[10 * 21 + 10], p.vertexMassKg / 4, 1e-9);
  for (float mi : fine.masses()) EXPECT_GT(mi, 0.0f);
}

TEST(ClothModel, RejectsMeshesThatCannotBeSimulated) {
  TriMesh good = makeClothGrid(2, 2, 0.02f);
  good.normals.clear();  // the edits below add vertices
  ASSERT_EQ(validateClothMesh(good), "");
  {
    TriMesh m = good;  // a collinear face
    m.vertices.push_back(Vec3f(0.01f, 0, 0));
    m.faces.push_back(Vec3i(0, 1, 9));
    expectRejected([&] { ClothModel::fromMesh(m, 2.0, "shirt.ply"); },
                   {"shirt.ply", "face 8", "zero area"});
  }
  {
    TriMesh m = good;  // two vertices at the same place
    m.vertices.push_back(m.vertices[4]);
    m.faces.push_back(Vec3i(9, 5, 7));
    expectRejected([&] { ClothModel::fromMesh(m, 2.0, "shirt.ply"); },
                   {"vertices 4 and 9", "duplicates"});
  }
  {
    TriMesh m = good;  // two more faces on edge (0, 1), one on each side
    m.vertices.push_back(Vec3f(0.01f, 0.0f, 0.02f));
    m.vertices.push_back(Vec3f(0.01f, 0.0f, -0.02f));
    m.faces.push_back(Vec3i(0, 1, 9));
    m.faces.push_back(Vec3i(1, 0, 10));
    expectRejected([&] { ClothModel::fromMesh(m, 2.0); },
                   {"edge (0, 1)", "non-manifold", "3 faces"});
  }
  {
    TriMesh m = good;  // one face flipped
    std::swap(m.faces[3][1], m.faces[3][2]);
    expectRejected([&] { ClothModel::fromMesh(m, 2.0); }, {"inconsistent orientation"});
  }
  {
    TriMesh m = good;  // a vertex in no face
    m.vertices.push_back(Vec3f(1, 1, 1));
    expectRejected([&] { ClothModel::fromMesh(m, 2.0); }, {"vertex 9", "no face"});
  }
  {
    TriMesh m = good;
    m.faces[2] = Vec3i(3, 3, 4);
    expectRejected([&] { ClothModel::fromMesh(m, 2.0); }, {"face 2", "repeats a vertex"});
  }
  {
    TriMesh m = good;
    m.faces[1][2] = 42;
    expectRejected([&] { ClothModel::fromMesh(m, 2.0); }, {"face 1", "42"});
  }
  {
    TriMesh m = good;
    m.vertices[3].x() = std::numeric_limits<float>::quiet_NaN();
    expectRejected([&] { ClothModel::fromMesh(m, 2.0); }, {"vertex 3", "not finite"});
  }
  expectRejected([&] { ClothModel::fromMesh(TriMesh{}, 2.0); }, {"no faces"});
  expectRejected([&] { ClothModel::fromMesh(good, 0.0); }, {"density"});
}

TEST(ClothModel, FromElements) {
  const ClothModel m = ClothModel::fromElements({Vec3f(0, 0, 0), Vec3f(0.02f, 0, 0)},
                                                {0.001f, 0.001f}, {{0, 1}}, {});
  EXPECT_EQ(m.stretchSprings().size(), 1);
  EXPECT_FLOAT_EQ(m.stretchSprings().restLength[0], 0.02f);
  EXPECT_EQ(m.incidence().freeSprings.size(), 1u);
  EXPECT_THROW(ClothModel::fromElements({Vec3f(0, 0, 0)}, {0.0f}, {}, {}), std::invalid_argument);
  EXPECT_THROW(ClothModel::fromElements({Vec3f(0, 0, 0)}, {1.0f}, {{0, 3}}, {}),
               std::invalid_argument);
}

TEST(ClothParams, ReadsTheClothSection) {
  const Config c = defaultConfig();
  const ClothParams p = ClothParams::fromConfig(c);
  EXPECT_EQ(p.material, "middle");
  EXPECT_FLOAT_EQ(p.stretchK, 800.0f);
  EXPECT_FLOAT_EQ(p.torsionW, 0.05f);
  EXPECT_FLOAT_EQ(p.dt, 0.00033f);
  EXPECT_EQ(p.stepsPerFrame, 100);
  EXPECT_FLOAT_EQ(p.vertexMassKg, 0.001f);
  EXPECT_FLOAT_EQ(p.referenceEdgeM, 0.02f);
  EXPECT_EQ(p.dampingMode, DampingMode::kForce);
  EXPECT_FLOAT_EQ(p.damping, 0.1f);
  EXPECT_FLOAT_EQ(p.gravity, 9.81f);
  EXPECT_EQ(p.integrator, ClothIntegrator::kSymplecticEuler);
  const ClothParams hard = ClothParams::fromConfig(c, "hard");
  EXPECT_FLOAT_EQ(hard.stretchK, 1300.0f);
  EXPECT_FLOAT_EQ(hard.torsionW, 0.1f);
  const ClothParams soft = ClothParams::fromConfig(c, "soft");
  EXPECT_FLOAT_EQ(soft.stretchK, 300.0f);
  EXPECT_FLOAT_EQ(soft.torsionW, 0.01f);
  // Other frame rates: steps = round(frame interval / dt).
  EXPECT_EQ(p.stepsForFrameInterval(1.0 / 30.0), 101);
  EXPECT_EQ(p.stepsForFrameInterval(1.0 / 60.0), 51);
  EXPECT_EQ(p.stepsForFrameInterval(1e-6), 1);
  // forMaterial reads the same defaults; the struct's compiled defaults mirror them.
  const ClothParams m = ClothParams::forMaterial("hard"), d;
  EXPECT_EQ(m.stretchK, hard.stretchK);
  EXPECT_EQ(m.torsionW, hard.torsionW);
  EXPECT_EQ(ClothParams::forMaterial("middle").stretchK, d.stretchK);
  EXPECT_EQ(ClothParams::forMaterial("middle").torsionW, d.torsionW);
  EXPECT_EQ(p.dt, d.dt);
  EXPECT_EQ(p.damping, d.damping);
  EXPECT_EQ(p.vertexMassKg, d.vertexMassKg);
  EXPECT_EQ(p.torsionLeverFloor, d.torsionLeverFloor);
  EXPECT_THROW(ClothParams::forMaterial("silk"), UsageError);
}

TEST(CollisionParams, ReadTheirConfigSectionsAndRejectBadValues) {
  const Config c = defaultConfig();
  const BodyCollisionParams b = BodyCollisionParams::fromConfig(c);
  EXPECT_FLOAT_EQ(b.thickness, 0.004f);
  EXPECT_FLOAT_EQ(b.searchRadius, 0.02f);
  EXPECT_FLOAT_EQ(b.slideRadius, 0.005f);
  EXPECT_FLOAT_EQ(b.friction, 0.3f);
  const ClothCcdParams p = ClothCcdParams::fromConfig(c);
  const ClothCcdParams builtIn;  // the struct's defaults are the config's
  EXPECT_FLOAT_EQ(p.eta, builtIn.eta);
  EXPECT_FLOAT_EQ(p.hysteresis, builtIn.hysteresis);
  EXPECT_EQ(p.maxPasses, builtIn.maxPasses);
  EXPECT_FLOAT_EQ(p.reach, builtIn.reach);
  EXPECT_FLOAT_EQ(p.maxReach, builtIn.maxReach);
  EXPECT_FLOAT_EQ(p.localBudget, builtIn.localBudget);
  EXPECT_EQ(p.framesPerSearch, builtIn.framesPerSearch);
  EXPECT_EQ(p.selfCollision, builtIn.selfCollision);
  EXPECT_EQ(p.selfRings, builtIn.selfRings);
  EXPECT_EQ(p.layerOrder, builtIn.layerOrder);
  EXPECT_FLOAT_EQ(p.lowerLayerWeight, builtIn.lowerLayerWeight);
  Config off = c;
  off.set("cloth.ccd.self_collision=false");
  EXPECT_FALSE(ClothCcdParams::fromConfig(off).selfCollision);
  for (const char* bad : {"cloth.ccd.eta_m=0", "cloth.ccd.hysteresis=0.5", "cloth.ccd.self_rings=0",
                          "cloth.ccd.max_reach_m=0.001", "cloth.collision.slide_radius_m=0"}) {
    Config x = c;
    x.set(bad);
    EXPECT_THROW({ ClothCcdParams::fromConfig(x); BodyCollisionParams::fromConfig(x); }, UsageError) << bad;
  }
}

TEST(ClothParams, RejectsBadValues) {
  Config c = defaultConfig();
  EXPECT_THROW(ClothParams::fromConfig(c, "silk"), UsageError);
  try {
    ClothParams::fromConfig(c, "silk");
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("soft, middle, hard"), std::string::npos) << e.what();
  }
  Config x = c;
  x.set("cloth.integrator=implicit_euler");  // not one of symplectic_euler, xpbd
  EXPECT_THROW(ClothParams::fromConfig(x), UsageError);
  Config d = c;
  d.set("cloth.damping_mode=quadratic");
  EXPECT_THROW(ClothParams::fromConfig(d), UsageError);
  Config n = c;
  n.set("cloth.dt_s=-0.001");
  EXPECT_THROW(ClothParams::fromConfig(n), UsageError);
  Config s = c;
  s.set("cloth.damping_mode=per_step");
  s.set("cloth.damping=1.5");
  EXPECT_THROW(ClothParams::fromConfig(s), UsageError);
  for (auto m : {DampingMode::kForce, DampingMode::kLinear, DampingMode::kPerStep}) {
    EXPECT_STRNE(dampingModeName(m), "?");
  }
}

}  // namespace
}  // namespace simulcap
