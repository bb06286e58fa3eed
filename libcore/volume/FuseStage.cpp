#include "volume/FuseStage.h"

#include <chrono>
#include <cmath>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Json.h"
#include "base/Log.h"
#include "body/Kinematics.h"
#include "io/PngIO.h"
#include "io/RgbdSequence.h"
#include "render/MeshPreview.h"
#include "scene/PersonMask.h"
#include "stage/Stage.h"
#include "io/PlyIO.h"
#include "volume/TurnaroundFusion.h"
#include "volume/VdbIO.h"
#include "volume/VolumePreview.h"

namespace simulcap {

namespace {

/// @brief Frame @p f's depth in metres inside its person mask, the points near the floor dropped.
cv::Mat personDepth(const RgbdSequence& seq, int f, const WorldFrame& world, const PersonMaskParams& mask,
                    double floorClearanceM) {
  const PinholeCamera& camera = seq.camera().intrinsics;
  cv::Mat depth = seq.readDepthMetres(f);
  cv::Mat person;
  try {
    person = personMask(depth, camera, world.floor, mask).mask;
  } catch (const std::runtime_error& e) {
    throw InputError(seq.main().depthPath(f), e.what());
  }
  depth.setTo(0.0f, person == 0);
  dropNearFloor(depth, camera, world.floor, floorClearanceM);
  return depth;
}

OrderedJson frameRow(int f, double readMs, const TurnaroundFrameStats& s, bool deformed) {
  OrderedJson row;
  row["frame"] = f;
  row["read_and_mask_ms"] = readMs;
  row["normals_ms"] = s.normalsMs;
  row["deform_ms"] = s.deformMs;
  row["integrate_ms"] = s.integrateMs;
  row["updated_voxels"] = s.integrate.updated;
  row["labelled_voxels"] = s.integrate.labelled;
  if (deformed) {
    const DeformationFitStats& fit = s.deformation;
    row["deform_points"] = fit.points;
    row["deform_pairs"] = fit.pairs;
    row["deform_rms_before_mm"] = 1e3 * fit.rmsBeforeM;
    row["deform_rms_after_mm"] = 1e3 * fit.rmsAfterM;
    row["deform_max_translation_mm"] = 1e3 * fit.maxTranslationM;
    row["deform_cg_iterations"] = fit.cgIterations;
  }
  return row;
}

}  // namespace

double totalTurn(const std::vector<BodyPose>& poses) {
  double turn = 0;
  for (std::size_t i = 1; i < poses.size(); ++i) turn += facingTurn(poses[i - 1], poses[i]);
  return turn;
}

void checkFuseInputs(const RgbdSequence& seq, const FuseStageInputs& in, const fs::path& posesFile) {
  const FrameRange range = *seq.turnaround();
  if (static_cast<int>(in.turnPoses.size()) != range.size()) {
    throw InputError(posesFile, "does not cover the turn-around, frames " + std::to_string(range.first) + "-" +
                                    std::to_string(range.end - 1));
  }
  if (totalTurn(in.turnPoses) < M_PI / 2) {
    throw InputError(posesFile, "the turn-around turns " +
                                    std::to_string(static_cast<int>(totalTurn(in.turnPoses) * 180 / M_PI)) +
                                    " degrees, less than a quarter turn");
  }
  for (int f = range.first; f < range.end; ++f) {
    const fs::path p = in.parseDir / "labels" / frameFileName(f, ".png");
    if (!fs::is_regular_file(p)) throw InputError(p, "missing");
  }
}

void runFuseStage(StageContext& ctx, const RgbdSequence& seq, const fs::path& seqDir, const FuseStageInputs& in) {
  const FrameRange range = *seq.turnaround();
  const PinholeCamera& camera = seq.camera().intrinsics;
  const Config& config = ctx.config();
  const TurnaroundFusionParams params = TurnaroundFusionParams::fromConfig(config);
  const PersonMaskParams maskParams = PersonMaskParams::fromConfig(config);
  const int checkpointEvery = config.get<int>("fuse.checkpoint_every");
  const double floorClearance = config.get<double>("fuse.floor_clearance_m");
  if (checkpointEvery < 0) throw UsageError("config: fuse.checkpoint_every must be >= 0");

  const auto t0 = std::chrono::steady_clock::now();
  TurnaroundFusion fusion(in.model, in.turnPoses.front(), in.world.worldToMain, params);
  if (fusion.nodeCount() > 0) {
    logInfo("fuse: " + std::to_string(fusion.nodeCount()) + " deformation nodes, " +
            std::to_string(fusion.edgeCount()) + " edges");
  }
  const double setupS = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::vector<std::pair<std::string, fs::path>> provenance = {{"sequence", seqDir}, {"parse", in.parseDir}};
  provenance.insert(provenance.end(), in.provenance.begin(), in.provenance.end());
  StageOutput& out = ctx.openOutput(provenance);
  // Checkpoint: fuse.json (the next frame, the rows so far) names the volume's state file
  // fuse_<next>.bin, written before it: the JSON is the commit point.
  const fs::path checkpoint = out.checkpointDir() / "fuse.json";
  auto stateFile = [&](int next) { return out.checkpointDir() / ("fuse_" + std::to_string(next) + ".bin"); };
  int start = range.first;
  OrderedJson frames = OrderedJson::array();
  if (fs::is_regular_file(checkpoint)) {
    const OrderedJson done = readJsonFile(checkpoint);
    start = jsonField<int>(done, "next_frame", checkpoint);
    if (start <= range.first || start > range.end || !done.contains("frames") ||
        static_cast<int>(done["frames"].size()) != start - range.first) {
      throw InputError(checkpoint, "does not match the turn-around");
    }
    const std::vector<float> state = readFloatFile(stateFile(start));
    if (state.size() != fusion.stateSize()) throw InputError(stateFile(start), "a checkpoint of another band or deformation");
    fusion.restore(state);
    frames = done["frames"];
    logInfo("fuse: resuming at frame " + std::to_string(start));
  }
  {
    auto step = ctx.step("integrate");
    Progress progress("fuse", range.size());
    progress.setDone(start - range.first);
    for (int f = start; f < range.end; ++f) {
      const auto a0 = std::chrono::steady_clock::now();
      const cv::Mat depth = personDepth(seq, f, in.world, maskParams, floorClearance);
      const fs::path labelFile = in.parseDir / "labels" / frameFileName(f, ".png");
      const cv::Mat labels = readLabelPng(labelFile);
      if (labels.size() != depth.size()) throw InputError(labelFile, "size differs from the depth");
      const cv::Mat color = seq.readColor(f);
      const double readMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - a0).count();
      const TurnaroundFrameStats s = fusion.fuse(depth, labels, color, in.turnPoses[f - range.first], camera);
      frames.push_back(frameRow(f, readMs, s, fusion.nodeCount() > 0));
      if (checkpointEvery > 0 && (f - range.first + 1) % checkpointEvery == 0 && f + 1 < range.end) {
        writeFloatFile(stateFile(f + 1), fusion.state());
        writeJsonAtomic(checkpoint, OrderedJson{{"next_frame", f + 1}, {"frames", frames}});
        std::error_code ignored;  // the state this one replaces
        if (f + 1 - checkpointEvery > range.first) fs::remove(stateFile(f + 1 - checkpointEvery), ignored);
      }
      progress.tick();
    }
  }
  const auto e0 = std::chrono::steady_clock::now();
  const FusedVolumes v = fusion.extract();
  openvdb::MetaMap meta;
  meta.insertMeta("first_frame", openvdb::Int32Metadata(range.first));
  meta.insertMeta("frame", openvdb::StringMetadata("canonical: main camera at the first turn-around frame"));
  out.write("tsdf.vdb", [&](const fs::path& t) { writeVdb(t, {v.distance, v.weight}, meta); });
  out.write("parsing.vdb", [&](const fs::path& t) {
    writeVdb(t, {v.labels[0], v.labels[1], v.labels[2], v.color}, meta);
  });
  out.write("surface.ply", [&](const fs::path& t) { writePly(t, v.surface); });
  MeshPreviewOptions view;
  view.views = 4;
  const cv::Mat png = renderMeshPreview({&v.surface}, view);
  out.write("surface.png", [&](const fs::path& t) { writePng(t, png); });
  const cv::Mat slices = renderVolumeSlices(*v.distance, static_cast<float>(params.tsdf.truncationM));
  out.write("slices.png", [&](const fs::path& t) { writePng(t, slices); });
  OrderedJson report;
  report["stage"] = "fuse";
  report["first_frame"] = range.first;
  report["frames"] = range.size();
  report["band_voxels"] = fusion.tsdf().voxelCount();
  report["deformation_nodes"] = fusion.nodeCount();
  report["setup_s"] = setupS;
  report["extract_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - e0).count();
  report["surface_vertices"] = static_cast<int>(v.surface.vertices.size());
  report["per_frame"] = frames;
  out.writeJson("report.json", report);
}

}  // namespace simulcap
