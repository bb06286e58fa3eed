// simulcap-oracle <stage> SEQ --output DIR: a stage's artifact written from the sequence's
// ground truth (gt/), so that any stage can be swapped for the truth in the pipeline (the
// ablations "with true poses" and the ideal capture). Capture stages never read gt/.


#include <opencv2/core.hpp>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Log.h"
#include "base/Json.h"
#include "body/BodyModelIO.h"
#include "io/JointTrack.h"
#include "io/PngIO.h"
#include "io/RgbdSequence.h"
#include "parse/ColorModel.h"
#include "parse/GarmentLabels.h"
#include "scene/WorldFrame.h"
#include "stage/Stage.h"
#include "track/TrackingLoop.h"
#include "volume/FuseStage.h"
#include "io/PlyIO.h"
#include "mesh/Remesh.h"
#include "render/MeshPreview.h"

using namespace simulcap;

namespace {

/// @brief The world frame of gt/body/info.json's world_to_main (the floor y = 0).
WorldFrame gtWorldFrame(const fs::path& gtInfo, int sourceFrame) {
  const OrderedJson info = readJsonFile(gtInfo);
  const std::vector<double> T = jsonField<std::vector<double>>(info, "world_to_main", gtInfo);
  if (T.size() != 16) throw InputError(gtInfo, "\"world_to_main\" must hold 16 numbers");
  WorldFrame world;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) world.worldToMain(r, c) = T[4 * r + c];
  world.floor = floorOfWorldToMain(world.worldToMain);
  world.sourceFrame = sourceFrame;
  return world;
}

StageCommand parseCommand() {
  CommandSpec spec;
  spec.name = "parse";
  spec.summary = "the parse artifact from gt/ (the ground-truth labels)";
  spec.description =
      "Writes what simulcap-parse writes, from the ground truth: labels/%06d.png (gt/labels), "
      "colors.json (the colour model fitted on the first turn-around frame with gt/labels as "
      "its prior, every label firm), floor.json (the floor y = 0 of gt/body/info.json's "
      "world_to_main) and report.json (label fractions per frame).";
  spec.configSections = {"parse"};
  spec.positional("SEQ", "the sequence with its ground truth");
  return {spec, [](StageContext& ctx) {
            const fs::path seqDir = ctx.args().positional(0);
            const RgbdSequence seq = RgbdSequence::open(seqDir);
            if (!seq.groundTruth().labels) throw InputError(seqDir / "gt/labels", "missing");
            const int first = seq.turnaround() ? seq.turnaround()->first : 0;
            const WorldFrame world = gtWorldFrame(seqDir / "gt/body/info.json", first);
            GarmentColorModel colors;
            try {
              colors = GarmentColorModel::fit(seq.readColor(first), seq.readGtLabels(first),
                                              ColorModelParams::fromConfig(ctx.config()),
                                              static_cast<unsigned>(ctx.seed()));
            } catch (const std::runtime_error& e) {
              throw InputError(seq.main().colorPath(first), e.what());
            }
            StageOutput& out = ctx.openOutput({{"sequence", seqDir}});
            OrderedJson frames = OrderedJson::array();
            Progress progress("oracle parse", seq.frameCount());
            for (int f = 0; f < seq.frameCount(); ++f) {
              const cv::Mat labels = seq.readGtLabels(f);
              out.write("labels/" + frameFileName(f, ".png"), [&](const fs::path& t) { writePng(t, labels); });
              frames.push_back(labelFractions(labels, f));
              progress.tick();
            }
            out.writeJson("colors.json", colors.toJson());
            out.write("floor.json", [&](const fs::path& t) { writeWorldFrame(t, world); });
            OrderedJson report;
            report["stage"] = "parse";
            report["source"] = "oracle: gt/labels";
            report["first_frame"] = first;
            report["frames"] = seq.frameCount();
            report["per_frame"] = frames;
            out.writeJson("report.json", report);
          }};
}


StageCommand trackBodyCommand() {
  CommandSpec spec;
  spec.name = "track-body";
  spec.summary = "the track-body artifact from gt/ (true poses with gt/body/model.body)";
  spec.description =
      "Writes what simulcap-track-body writes, from the ground truth: poses.json (the frames "
      "of gt/body/poses.json, world frame), body.body (gt/body/model.body: the poses move "
      "that body only), joints.json (gt/joints.json's frames), floor.json (the floor y = 0 "
      "of gt/body/info.json's world_to_main) and frames.csv with the frame numbers and "
      "empty energy columns (the oracle optimises nothing). Takes the options of "
      "simulcap-track-body that select frames; the others (--body, --floor, --prior) are "
      "refused, since the truth fixes them.";
  spec.positional("SEQ", "the sequence with its ground truth");
  spec.option("frames", "WHICH", "turnaround, performance or all", "all");
  return {spec, [](StageContext& ctx) {
            const fs::path seqDir = ctx.args().positional(0);
            const RgbdSequence seq = RgbdSequence::open(seqDir);
            const FrameRange range = selectFrameRange(seq, ctx.args().value("frames"));
            const fs::path gtPoses = seqDir / "gt/body/poses.json", gtBody = seqDir / "gt/body/model.body";
            const fs::path gtInfo = seqDir / "gt/body/info.json", gtJoints = seqDir / "gt/joints.json";
            const BodyModel body = readBodyModel(gtBody);
            PoseSequence all = readPoseSequence(gtPoses);
            requirePosesMatchBody(all, bodyRestJoints(body), gtPoses, gtBody);
            if (all.firstFrame != 0 || static_cast<int>(all.frames.size()) != seq.frameCount()) {
              throw InputError(gtPoses, "must cover the whole sequence (" +
                                            std::to_string(seq.frameCount()) + " frames)");
            }
            const JointTrack gtTrack = readJointTrack(gtJoints, seq.frameCount());
            const WorldFrame world = gtWorldFrame(gtInfo, range.first);

            StageOutput& out = ctx.openOutput({{"sequence", seqDir}});
            PoseSequence poses = all;
            poses.firstFrame = range.first;
            poses.frames.assign(all.frames.begin() + range.first, all.frames.begin() + range.end);
            poses.restJoints = bodyRestJoints(body);
            JointTrack joints = gtTrack;
            joints.firstFrame = range.first;
            joints.frames.assign(gtTrack.frames.begin() + range.first, gtTrack.frames.begin() + range.end);
            std::string csv = kFrameTableHeader;  // the frames, no energies (nothing optimised)
            for (int f = range.first; f < range.end; ++f) csv += std::to_string(f) + ",,,,,,,,0,0,0,\n";
            out.write("poses.json", [&](const fs::path& t) { writePoseSequence(t, poses); });
            out.write("body.body", [&](const fs::path& t) { writeBodyModel(t, body); });
            out.writeText("joints.json", jointTrackText(joints));
            out.write("floor.json", [&](const fs::path& t) { writeWorldFrame(t, world); });
            out.writeText("frames.csv", csv);
          }};
}


StageCommand fuseCommand() {
  CommandSpec spec;
  spec.name = "fuse";
  spec.summary = "the fuse artifact from the true poses, body and floor (gt/)";
  spec.description =
      "Runs the fusion of simulcap-fuse with the inputs the tracker would give taken from "
      "the ground truth: the turn-around frames of gt/body/poses.json, the body "
      "gt/body/model.body and the floor of gt/body/info.json's world_to_main (the ablation "
      "\"fusion with true poses\", and the fuse stage measured on its own). The labels "
      "come from --parse (simulcap-parse's or simulcap-oracle parse's). Writes what "
      "simulcap-fuse writes, with the same config sections.";
  spec.configSections = {"depth", "person", "fuse"};
  spec.positional("SEQ", "the sequence with its ground truth");
  spec.option("parse", "DIR", "the parse artifact (labels/%06d.png)");
  return {spec, [](StageContext& ctx) {
            const fs::path seqDir = ctx.args().positional(0);
            if (!ctx.args().given("parse")) throw UsageError("--parse is required");
            const RgbdSequence seq = RgbdSequence::open(seqDir);
            if (!seq.turnaround()) throw InputError(seqDir / "sequence.json", "no turn-around range");
            const FrameRange range = *seq.turnaround();
            const fs::path gtPoses = seqDir / "gt/body/poses.json", gtBody = seqDir / "gt/body/model.body";
            const fs::path gtInfo = seqDir / "gt/body/info.json";
            FuseStageInputs in;
            in.parseDir = ctx.args().value("parse");
            in.model = readBodyModel(gtBody);
            const PoseSequence all = readPoseSequence(gtPoses);
            requirePosesMatchBody(all, bodyRestJoints(in.model), gtPoses, gtBody);
            if (all.firstFrame != 0 || static_cast<int>(all.frames.size()) != seq.frameCount()) {
              throw InputError(gtPoses, "must cover the whole sequence (" + std::to_string(seq.frameCount()) + " frames)");
            }
            in.world = gtWorldFrame(gtInfo, range.first);
            in.turnPoses.assign(all.frames.begin() + range.first, all.frames.begin() + range.end);
            in.provenance = {{"poses", gtPoses}, {"body", gtBody}, {"floor", gtInfo}};
            checkFuseInputs(seq, in, gtPoses);
            runFuseStage(ctx, seq, seqDir, in);
          }};
}

StageCommand meshCommand() {
  CommandSpec spec;
  spec.name = "mesh";
  spec.summary = "the mesh artifact from gt/ (gt/canonical/outer.ply as dressed.ply)";
  spec.description =
      "Writes what simulcap-mesh writes, from the ground truth: dressed.ply is "
      "gt/canonical/outer.ply (the closed outer envelope of the canonical dressed body, "
      "canonical main-camera coordinates), report.json its checks (closed, 2-manifold, one "
      "component, genus, edge statistics; self-intersection is not tested: the envelope's "
      "2 mm cells make that slow) and dressed.png. --fuse is accepted and only recorded, so "
      "that MESH=\"simulcap-oracle mesh SEQ\" takes simulcap-mesh's arguments. The envelope "
      "is meshed at 2 mm, not remeshed to 2 cm.";
  spec.positional("SEQ", "the sequence with its ground truth");
  spec.option("fuse", "DIR", "recorded only (the pipeline passes it)");
  return {spec, [](StageContext& ctx) {
            const fs::path seqDir = ctx.args().positional(0);
            const fs::path outerFile = seqDir / "gt/canonical/outer.ply";
            if (!fs::is_regular_file(outerFile)) {
              throw InputError(outerFile, "missing (a sequence from an older generator: generate it again)");
            }
            const TriMesh outer = readPly(outerFile);
            if (outer.faces.empty()) throw InputError(outerFile, "no faces");
            const MeshReport r = meshReport(outer, 0.02, 0.3, false);
            std::vector<std::pair<std::string, fs::path>> inputs = {{"sequence", seqDir}};
            if (ctx.args().given("fuse")) inputs.emplace_back("fuse", ctx.args().value("fuse"));
            StageOutput& out = ctx.openOutput(inputs);
            out.write("dressed.ply", [&](const fs::path& t) { writePly(t, outer); });
            MeshPreviewOptions view;
            view.views = 4;
            const cv::Mat png = renderMeshPreview({&outer}, view);
            out.write("dressed.png", [&](const fs::path& t) { writePng(t, png); });
            OrderedJson report;
            report["stage"] = "mesh";
            report["source"] = "gt/canonical/outer.ply";
            report["dressed"] = meshReportJson(r);
            out.writeJson("report.json", report);
          }};
}

}  // namespace

int main(int argc, char** argv) {
  return runStageCommands(argc, argv, "oracle", "write a stage's artifact from the ground truth",
                          {trackBodyCommand(), parseCommand(), fuseCommand(), meshCommand()});
}
