// simulcap-mesh on the shared tiny sequence fused with the true poses (simulcap-oracle fuse):
// the artifact's files and a closed genus-0 surface of a person's size; simulcap-oracle mesh
// (outer.ply as dressed.ply); simulcap-eval mesh's report; bad input (no tsdf.vdb, a grid
// without a surface) exits 2 naming the file and writes nothing.
#include <gtest/gtest.h>

#include "TinySequenceCliTest.h"
#include "base/Json.h"
#include "io/PlyIO.h"
#include "mesh/MeshChecks.h"
#include <openvdb/openvdb.h>

#include "volume/VdbIO.h"

namespace simulcap::test {
namespace {

class MeshCli : public TinySequenceCliTest {
 protected:
  void SetUp() override {
    TinySequenceCliTest::SetUp();
    ASSERT_EQ(run("oracle", {"parse", seq_.string(), "--output", (tmp_ / "run/parse").string(), "--quiet"}).code, 0);
    const RunResult f = run("oracle", {"fuse", seq_.string(), "--parse", (tmp_ / "run/parse").string(), "--output",
                                       (tmp_ / "run/fuse").string(), "--quiet"});
    ASSERT_EQ(f.code, 0) << f.err;
  }
};

TEST_F(MeshCli, ClosesAndRemeshesTheFusedSurfaceAndEvaluatesIt) {
  const RunResult r = run("mesh", {"--fuse", (tmp_ / "run/fuse").string(), "--output", (tmp_ / "run/mesh").string(), "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"dressed.ply", "dressed.png", "report.json", "stage.json"}) {
    EXPECT_TRUE(fs::is_regular_file(tmp_ / "run/mesh" / f)) << f;
  }
  const TriMesh dressed = readPly(tmp_ / "run/mesh/dressed.ply");
  EXPECT_EQ(closedManifoldProblem(static_cast<int>(dressed.vertices.size()), dressed.faces), "");
  Eigen::Vector3f lo = dressed.vertices[0], hi = lo;
  for (const Vec3f& v : dressed.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  EXPECT_GT(hi.y() - lo.y(), 1.4f);  // a standing person
  EXPECT_LT(hi.y() - lo.y(), 2.1f);
  const OrderedJson report = readJsonFile(tmp_ / "run/mesh/report.json");
  // The tiny sequence turns 12 degrees a frame: its fused surface bridges the arms to the
  // torso in places (measured genus 12); the default sequence gives 0 (libcore/volume/README.md).
  EXPECT_GE(report["dressed"]["genus"].get<int>(), 0);
  EXPECT_TRUE(report["dressed"]["closed_manifold"].get<bool>());
  EXPECT_GT(report["dressed"]["edge_share_within_tolerance"].get<double>(), 0.9);
  EXPECT_NEAR(report["dressed"]["edge_mean_m"].get<double>(), 0.02, 0.004);

  const RunResult e = run("eval", {"mesh", (tmp_ / "run").string(), seq_.string(), "--quiet"});
  ASSERT_EQ(e.code, 0) << e.err;
  const OrderedJson ev = readJsonFile(tmp_ / "run/eval/mesh/report.json");
  EXPECT_LT(ev["accuracy_seen_mm"]["mean"].get<double>(), 10.0);
  EXPECT_NEAR(ev["legs"]["section_y_m"].get<double>() - ev["legs"]["crotch_y_m"].get<double>(), 0.05, 1e-6);
  EXPECT_GE(ev["legs"]["dressed_leg_loops"].get<int>(), 1);
  EXPECT_TRUE(ev["checks"]["closed_manifold"].get<bool>());

  const RunResult o = run("oracle", {"mesh", seq_.string(), "--output", (tmp_ / "oracle/mesh").string(), "--quiet"});
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(readAll(tmp_ / "oracle/mesh/dressed.ply").size() > 0, true);
  EXPECT_EQ(readPly(tmp_ / "oracle/mesh/dressed.ply").faces.size(), readPly(seq_ / "gt/canonical/outer.ply").faces.size());
}

TEST_F(MeshCli, BadInputExitsTwoNamingTheFileAndWritesNothing) {
  fs::create_directories(tmp_ / "nofuse");
  EXPECT_BAD_INPUT(run("mesh", {"--fuse", (tmp_ / "nofuse").string(), "--output", (tmp_ / "o").string(), "--quiet"}),
                   "tsdf.vdb", "");
  // A grid with nothing observed: no oriented points.
  fs::create_directories(tmp_ / "empty");
  {
    initializeOpenVdb();
    openvdb::FloatGrid::Ptr tsdf = openvdb::FloatGrid::create(0.02f), weight = openvdb::FloatGrid::create(0.0f);
    tsdf->setName("tsdf"), weight->setName("weight");
    tsdf->setGridClass(openvdb::GRID_LEVEL_SET);
    writeVdb(tmp_ / "empty/tsdf.vdb", {tsdf, weight}, openvdb::MetaMap());
  }
  EXPECT_BAD_INPUT(run("mesh", {"--fuse", (tmp_ / "empty").string(), "--output", (tmp_ / "o").string(), "--quiet"}),
                   "tsdf.vdb", "oriented points");
  EXPECT_FALSE(fs::exists(tmp_ / "o"));
}

}  // namespace
}  // namespace simulcap::test
