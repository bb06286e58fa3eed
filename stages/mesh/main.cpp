// simulcap-mesh (issue 17): the fused surface closed and remeshed (paper Sec. 3, 5): the
// oriented points of fuse/tsdf.vdb, Poisson reconstruction at octree depth 8
// (libcore/volume/PoissonSurface.h), isotropic remeshing to about 2 cm edges and the checks
// segmentation and the simulator need (libcore/mesh/Remesh.h).

#include <chrono>

#include "base/Error.h"
#include "base/Json.h"
#include "base/Log.h"
#include "io/PlyIO.h"
#include "io/PngIO.h"
#include "mesh/Remesh.h"
#include "render/MeshPreview.h"
#include "stage/Stage.h"
#include "volume/PoissonSurface.h"
#include "volume/VdbIO.h"

using namespace simulcap;

namespace {

double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

int main(int argc, char** argv) {
  CommandSpec spec;
  spec.name = "mesh";
  spec.summary = "the fused surface closed by Poisson reconstruction and remeshed to about 2 cm";
  spec.description =
      "Reads --fuse DIR/tsdf.vdb (simulcap-fuse's). The oriented points are the level set's "
      "vertices in cells observed with at least mesh.min_weight, with the TSDF's gradient as "
      "normal. Poisson reconstruction (Kazhdan 2006) at octree depth mesh.poisson_depth on "
      "OpenVDB's sparse grid: the normals splatted and smoothed, the indicator solved by PCG "
      "over a band of mesh.band_cells around the points and what it encloses, its level at "
      "the points' mean, the largest component kept. Then CGAL's isotropic remeshing to "
      "mesh.edge_m (aimed mesh.edge_correction higher), where the result intersects itself "
      "the Poisson surface kept at its own resolution within mesh.edge_m of the intersections "
      "(doubling, up to 3 rounds), and the checks: closed, 2-manifold, one "
      "component, no self-intersection (a failure is an error, exit 2, nothing written); the "
      "genus is reported. Writes dressed.ply (canonical main-camera coordinates, metres), "
      "report.json (counts, edge statistics, genus, checks, per-step seconds) and dressed.png.";
  spec.configSections = {"mesh"};
  spec.option("fuse", "DIR", "the fuse artifact (tsdf.vdb)");
  return runStage(argc, argv, spec, [](StageContext& ctx) {
    if (!ctx.args().given("fuse")) throw UsageError("--fuse is required");
    const fs::path fuseDir = ctx.args().value("fuse"), tsdfFile = fuseDir / "tsdf.vdb";
    const Config& c = ctx.config();
    PoissonParams poisson;
    poisson.depth = c.get<int>("mesh.poisson_depth");
    poisson.bandCells = c.get<int>("mesh.band_cells");
    poisson.tolerance = c.get<double>("mesh.solver_tolerance");
    poisson.maxIterations = c.get<int>("mesh.solver_max_iterations");
    poisson.adaptivity = c.get<double>("mesh.adaptivity");
    const double minWeight = c.get<double>("mesh.min_weight"), edge = c.get<double>("mesh.edge_m");
    const double correction = c.get<double>("mesh.edge_correction"), tolerance = c.get<double>("mesh.edge_tolerance");
    const int iterations = c.get<int>("mesh.remesh_iterations");
    if (poisson.depth < 4 || poisson.depth > 11) throw UsageError("config: mesh.poisson_depth must be 4..11");
    if (poisson.bandCells < 1 || poisson.maxIterations < 1 || !(poisson.tolerance > 0))
      throw UsageError("config: mesh.band_cells, solver_max_iterations and solver_tolerance must be > 0");
    if (!(poisson.adaptivity >= 0 && poisson.adaptivity <= 1)) throw UsageError("config: mesh.adaptivity must be in [0, 1]");
    if (!(edge > 0) || !(correction > 0) || iterations < 1 || !(tolerance > 0))
      throw UsageError("config: mesh.edge_m, edge_correction, remesh_iterations and edge_tolerance must be > 0");

    const auto t0 = std::chrono::steady_clock::now();
    const openvdb::FloatGrid::Ptr tsdf = readVdbGrid<openvdb::FloatGrid>(tsdfFile, "tsdf");
    const openvdb::FloatGrid::Ptr weight = readVdbGrid<openvdb::FloatGrid>(tsdfFile, "weight");
    const double readS = secondsSince(t0);
    const auto t1 = std::chrono::steady_clock::now();
    const OrientedPoints points = orientedPointsOf(*tsdf, *weight, static_cast<float>(minWeight));
    const double pointsS = secondsSince(t1);
    if (points.points.size() < 1000) {
      throw InputError(tsdfFile, "only " + std::to_string(points.points.size()) +
                                     " oriented points in observed cells (at least 1000 needed)");
    }
    logInfo("mesh: " + std::to_string(points.points.size()) + " oriented points");
    StageOutput& out = ctx.openOutput({{"fuse", fuseDir}});
    PoissonStats ps;
    TriMesh closed;
    {
      auto step = ctx.step("poisson");
      try {
        closed = poissonSurface(points, poisson, &ps);
      } catch (const std::runtime_error& e) {
        throw InputError(tsdfFile, e.what());
      }
    }
    const auto t2 = std::chrono::steady_clock::now();
    TriMesh dressed;
    int avoidRounds = 0, intersectionsLeft = 0;
    {
      auto step = ctx.step("remesh");
      try {
        // Parts of the surface closer than the edge (the slot between a sleeve and the arm)
        // can cut each other at 2 cm: left finer there.
        dressed = remeshAvoidingSelfIntersections(closed, correction * edge, iterations, 3, edge, &avoidRounds,
                                                  &intersectionsLeft);
      } catch (const std::runtime_error& e) {
        throw InputError(tsdfFile, std::string("the Poisson surface cannot be remeshed: ") + e.what());
      }
    }
    const double remeshS = secondsSince(t2);
    const auto t3 = std::chrono::steady_clock::now();
    const MeshReport r = meshReport(dressed, edge, tolerance, true);
    const double checkS = secondsSince(t3);
    if (const std::string problem = r.problem(); !problem.empty()) {
      throw InputError(tsdfFile, "the remeshed surface fails a check: " + problem);
    }
    logInfo("mesh: " + std::to_string(r.vertices) + " vertices, genus " + std::to_string(r.genus) + ", " +
            std::to_string(static_cast<int>(100 * r.edgeShareWithin + 0.5)) + " % of edges within tolerance");
    out.write("dressed.ply", [&](const fs::path& t) { writePly(t, dressed); });
    MeshPreviewOptions view;
    view.views = 4;
    const cv::Mat png = renderMeshPreview({&dressed}, view);
    out.write("dressed.png", [&](const fs::path& t) { writePng(t, png); });
    OrderedJson report;
    report["stage"] = "mesh";
    report["oriented_points"] = static_cast<int>(points.points.size());
    OrderedJson p;
    p["cell_m"] = ps.cellM;
    p["domain_voxels"] = ps.domainVoxels;
    p["pcg_iterations"] = ps.iterations;
    p["pcg_relative_residual"] = ps.residual;
    p["iso_value"] = ps.isoValue;
    p["components_before"] = ps.components;
    p["vertices"] = static_cast<int>(closed.vertices.size());
    p["faces"] = static_cast<int>(closed.faces.size());
    report["poisson"] = p;
    report["dressed"] = meshReportJson(r);
    report["self_intersection_rounds"] = avoidRounds;  // remeshing again around intersections
    OrderedJson times;
    times["read_s"] = readS;
    times["oriented_points_s"] = pointsS;
    times["poisson_splat_s"] = ps.splatS;
    times["poisson_solve_s"] = ps.solveS;
    times["poisson_mesh_s"] = ps.meshS;
    times["remesh_s"] = remeshS;
    times["checks_s"] = checkS;
    times["poisson_and_remesh_s"] = ps.splatS + ps.solveS + ps.meshS + remeshS;
    report["seconds"] = times;
    out.writeJson("report.json", report);
  });
}
