// simulcap-fuse (part 1, issue 15): the canonical TSDF and parsing volume of the turn-around
// from given body poses (paper Sec. 3): every turn-around frame's depth, inside its person
// mask, fused into a band around the canonical body (libcore/volume/CanonicalTsdf.h), each
// voxel warped by the body's skinning; the parse labels and colours voted near the surface.

#include <chrono>
#include <cstdio>
#include <optional>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Json.h"
#include "base/Log.h"
#include "body/BodyMesh.h"
#include "body/BodyModelIO.h"
#include "image/Colorize.h"
#include "camera/DepthFilter.h"
#include "camera/PointCloud.h"
#include "io/PlyIO.h"
#include "io/PngIO.h"
#include "io/RgbdSequence.h"
#include "render/MeshPreview.h"
#include "scene/PersonMask.h"
#include "scene/WorldFrame.h"
#include "stage/Stage.h"
#include "volume/BodyWarp.h"
#include "volume/CanonicalTsdf.h"
#include "volume/EmbeddedDeformation.h"
#include "volume/Envelope.h"
#include "volume/VdbIO.h"
#include "volume/VolumePreview.h"

using namespace simulcap;

namespace {

CanonicalTsdfParams tsdfParams(const Config& c) {
  CanonicalTsdfParams p;
  p.voxelM = c.get<double>("fuse.voxel_m");
  p.truncationM = c.get<double>("fuse.truncation_m");
  p.bandOutsideM = c.get<double>("fuse.band_outside_m");
  p.bandInsideM = c.get<double>("fuse.band_inside_m");
  p.minViewCos = c.get<double>("fuse.min_view_cos");
  p.referenceDepthM = c.get<double>("fuse.reference_depth_m");
  p.maxWeight = c.get<double>("fuse.max_weight");
  if (!(p.voxelM > 0) || !(p.truncationM > 0) || !(p.bandOutsideM > 0) || !(p.bandInsideM > 0) ||
      !(p.referenceDepthM > 0) || !(p.maxWeight > 0)) {
    throw UsageError("config: fuse.voxel_m, truncation_m, band_*_m, reference_depth_m and max_weight must be > 0");
  }
  return p;
}

/// @brief The total turn (radians) of the root about the vertical over @p poses.
double totalTurn(const std::vector<BodyPose>& poses) {
  double turn = 0;
  for (std::size_t i = 1; i < poses.size(); ++i) turn += facingTurn(poses[i - 1], poses[i]);
  return turn;
}

}  // namespace

int main(int argc, char** argv) {
  CommandSpec spec;
  spec.name = "fuse";
  spec.summary = "the canonical TSDF and parsing volume of the turn-around, from given poses";
  spec.description =
      "Part 1 of the fuse stage (issue 15): the body poses are given (--poses with their "
      "--body, e.g. simulcap-oracle track-body's or simulcap-track-body's). The canonical "
      "frame is the main camera's at the first turn-around frame, the body posed there. A "
      "band around that body (fuse.band_outside_m out, fuse.band_inside_m in, fuse.voxel_m "
      "voxels) holds the TSDF; each voxel is skinned like the nearest body vertex and warped "
      "to every turn-around frame by the joints' relative transforms, then updated "
      "projectively from that frame's depth inside its person mask (libcore/volume/"
      "CanonicalTsdf.h). After the first frame an embedded deformation (node translations "
      "on top of the skinning, fuse.deformation) is first fitted to the depth from the "
      "surface fused so far, and each voxel is displaced by it: the clothes move on the "
      "body. Near the surface each voxel votes the frame's parse label and colour. "
      "Writes tsdf.vdb (tsdf, weight), parsing.vdb (upper, lower, skin, color), surface.ply "
      "(the zero level set, canonical main-camera coordinates, coloured by label; with "
      "fuse.observed_surface_only the faces in observed cells only), "
      "report.json (per-frame timing), surface.png and slices.png. Checkpointed every "
      "fuse.checkpoint_every frames: a killed run resumes to the same files.";
  spec.configSections = {"depth", "person", "fuse"};
  spec.positional("SEQ", "the RGBD sequence folder");
  spec.option("parse", "DIR", "the parse artifact (labels/%06d.png)");
  spec.option("floor", "FILE.json", "the world frame of the poses: the floor.json beside them (e.g. RUN/track-body/floor.json)");
  spec.option("poses", "FILE.json", "body poses covering the turn-around (world frame)");
  spec.option("body", "FILE.body", "the body the poses move");

  return runStage(argc, argv, spec, [](StageContext& ctx) {
    const Arguments& a = ctx.args();
    for (const char* k : {"parse", "floor", "poses", "body"}) {
      if (!a.given(k)) throw UsageError(std::string("--") + k + " is required (part 1 fuses given poses)");
    }
    const fs::path seqDir = a.positional(0), parseDir = a.value("parse");
    const fs::path posesFile = a.value("poses"), bodyFile = a.value("body");
    const RgbdSequence seq = RgbdSequence::open(seqDir);
    if (!seq.turnaround()) throw InputError(seqDir / "sequence.json", "no turn-around range");
    const FrameRange range = *seq.turnaround();
    const PinholeCamera& camera = seq.camera().intrinsics;
    const WorldFrame world = readWorldFrame(a.value("floor"));
    const BodyModel model = readBodyModel(bodyFile);
    const PoseSequence poses = readPoseSequence(posesFile);
    const JointPositions rest = bodyRestJoints(model);
    requirePosesMatchBody(poses, rest, posesFile, bodyFile);
    if (poses.firstFrame > range.first || poses.firstFrame + static_cast<int>(poses.frames.size()) < range.end) {
      throw InputError(posesFile, "does not cover the turn-around, frames " + std::to_string(range.first) + "-" +
                                      std::to_string(range.end - 1));
    }
    const std::vector<BodyPose> turn(poses.frames.begin() + (range.first - poses.firstFrame),
                                     poses.frames.begin() + (range.end - poses.firstFrame));
    if (totalTurn(turn) < M_PI / 2) {
      throw InputError(posesFile, "the turn-around turns " + std::to_string(static_cast<int>(totalTurn(turn) * 180 / M_PI)) +
                                      " degrees, less than a quarter turn");
    }
    for (int f = range.first; f < range.end; ++f) {
      const fs::path p = parseDir / "labels" / frameFileName(f, ".png");
      if (!fs::is_regular_file(p)) throw InputError(p, "missing");
    }
    const Config& config = ctx.config();
    const CanonicalTsdfParams params = tsdfParams(config);
    const PersonMaskParams maskParams = PersonMaskParams::fromConfig(config);
    const int checkpointEvery = config.get<int>("fuse.checkpoint_every");
    const double floorClearance = config.get<double>("fuse.floor_clearance_m");
    const bool useNormals = config.get<bool>("fuse.view_weight");
    const DepthParams depthParams = DepthParams::fromConfig(config);
    if (checkpointEvery < 0) throw UsageError("config: fuse.checkpoint_every must be >= 0");
    const EmbeddedDeformationParams deformParams = EmbeddedDeformationParams::fromConfig(config);
    if (const std::string problem = deformParams.validate(); !problem.empty()) throw UsageError("config: " + problem);

    // The canonical body: posed at the first turn-around frame, in main-camera coordinates.
    const TriMesh canonicalBody =
        transformMesh(posedBodyMesh(model, turn.front(), Eigen::VectorXd()), world.worldToMain.cast<float>());
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<PointSkin> bodySkin = pointSkinsOf(model);
    CanonicalTsdf tsdf(canonicalBody, bodySkin, params);
    // The non-rigid refinement: nodes on the canonical body, every band voxel bound once.
    std::optional<EmbeddedDeformation> deform;
    std::vector<NodeBinding> voxelBindings;
    if (deformParams.enabled) {
      deform.emplace(canonicalBody, bodySkin, deformParams);
      voxelBindings = deform->bind(tsdf.centres(), tsdf.skins());
      logInfo("fuse: " + std::to_string(deform->nodeCount()) + " deformation nodes, " +
              std::to_string(deform->edges().size()) + " edges");
    }
    const std::size_t stateSize = 9 * static_cast<std::size_t>(tsdf.voxelCount()) + (deform ? 3 * deform->nodeCount() : 0);
    auto stateOf = [&]() {
      std::vector<float> state = tsdf.state();
      if (deform)
        for (const Eigen::Vector3f& t : deform->translations()) state.insert(state.end(), t.data(), t.data() + 3);
      return state;
    };
    const double setupS = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    StageOutput& out = ctx.openOutput({{"sequence", seqDir}, {"parse", parseDir}, {"floor", a.value("floor")},
                                       {"poses", posesFile}, {"body", bodyFile}});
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
      std::vector<float> state = readFloatFile(stateFile(start));
      if (state.size() != stateSize) throw InputError(stateFile(start), "a checkpoint of another band or deformation");
      if (deform) {
        std::vector<Eigen::Vector3f> t(deform->nodeCount());
        const std::size_t at = 9 * static_cast<std::size_t>(tsdf.voxelCount());
        for (int j = 0; j < deform->nodeCount(); ++j) t[j] = Eigen::Vector3f(state[at + 3 * j], state[at + 3 * j + 1], state[at + 3 * j + 2]);
        deform->setTranslations(t);
        state.resize(at);
      }
      tsdf.restore(state);
      frames = done["frames"];
      logInfo("fuse: resuming at frame " + std::to_string(start));
    }
    {
      auto step = ctx.step("integrate");
      Progress progress("fuse", range.size());
      progress.setDone(start - range.first);
      for (int f = start; f < range.end; ++f) {
        const auto a0 = std::chrono::steady_clock::now();
        cv::Mat depth = seq.readDepthMetres(f);
        const cv::Mat labels = readLabelPng(parseDir / "labels" / frameFileName(f, ".png"));
        if (labels.size() != depth.size()) throw InputError(parseDir / "labels" / frameFileName(f, ".png"), "size differs from the depth");
        const cv::Mat color = seq.readColor(f);
        cv::Mat mask;
        try {
          mask = personMask(depth, camera, world.floor, maskParams).mask;
        } catch (const std::runtime_error& e) {
          throw InputError(seq.main().depthPath(f), e.what());
        }
        depth.setTo(0.0f, mask == 0);
        dropNearFloor(depth, camera, world.floor, floorClearance);
        const auto a1 = std::chrono::steady_clock::now();
        const auto warps =
            relativeJointTransforms(rest, turn.front(), turn[f - range.first], world.worldToMain);
        // The view-angle factor's and the deformation's normals from the bilateral-filtered
        // depth (the sensor's 1 cm noise at 2.5 m over 5 mm pixels leaves raw normals
        // meaningless).
        const cv::Mat filtered = useNormals || deform ? bilateralFilterDepth(depth, depthParams) : cv::Mat();
        const cv::Mat depthNormals = filtered.empty() ? cv::Mat() : normalMap(filtered, camera, depthParams);
        const auto a2 = std::chrono::steady_clock::now();
        std::vector<Eigen::Vector3f> displacement;
        DeformationFitStats fit;
        if (deform) {
          fit = deform->fitToSurface(tsdf, voxelBindings, warps, filtered, depthNormals, camera);
          displacement = deform->displacements(voxelBindings);
        }
        const auto a3 = std::chrono::steady_clock::now();
        const TsdfFrameStats s = tsdf.integrate(warps, depth, camera, useNormals ? depthNormals : cv::Mat(), labels,
                                                color, deform ? &displacement : nullptr);
        const auto a4 = std::chrono::steady_clock::now();
        OrderedJson row;
        row["frame"] = f;
        row["read_and_mask_ms"] = std::chrono::duration<double, std::milli>(a1 - a0).count();
        row["normals_ms"] = std::chrono::duration<double, std::milli>(a2 - a1).count();
        row["deform_ms"] = std::chrono::duration<double, std::milli>(a3 - a2).count();
        row["integrate_ms"] = std::chrono::duration<double, std::milli>(a4 - a3).count();
        row["updated_voxels"] = s.updated;
        row["labelled_voxels"] = s.labelled;
        if (deform) {
          row["deform_points"] = fit.points;
          row["deform_pairs"] = fit.pairs;
          row["deform_rms_before_mm"] = 1e3 * fit.rmsBeforeM;
          row["deform_rms_after_mm"] = 1e3 * fit.rmsAfterM;
          row["deform_max_translation_mm"] = 1e3 * fit.maxTranslationM;
          row["deform_cg_iterations"] = fit.cgIterations;
        }
        frames.push_back(row);
        if (checkpointEvery > 0 && (f - range.first + 1) % checkpointEvery == 0 && f + 1 < range.end) {
          writeFloatFile(stateFile(f + 1), stateOf());
          writeJsonAtomic(checkpoint, OrderedJson{{"next_frame", f + 1}, {"frames", frames}});
          std::error_code ignored;  // the state this one replaces
          if (f + 1 - checkpointEvery > range.first) fs::remove(stateFile(f + 1 - checkpointEvery), ignored);
        }
        progress.tick();
      }
    }
    const auto e0 = std::chrono::steady_clock::now();
    const openvdb::FloatGrid::Ptr distance = tsdf.distanceGrid();
    const std::array<openvdb::FloatGrid::Ptr, 3> labels = {tsdf.labelGrid(1), tsdf.labelGrid(2), tsdf.labelGrid(3)};
    const TriMesh levelSet = labelledLevelSet(*distance, labels);
    const openvdb::FloatGrid::Ptr weight = tsdf.weightGrid();
    const TriMesh surface = config.get<bool>("fuse.observed_surface_only") ? observedPart(levelSet, *weight) : levelSet;
    openvdb::MetaMap meta;
    meta.insertMeta("first_frame", openvdb::Int32Metadata(range.first));
    meta.insertMeta("frame", openvdb::StringMetadata("canonical: main camera at the first turn-around frame"));
    out.write("tsdf.vdb", [&](const fs::path& t) { writeVdb(t, {distance, weight}, meta); });
    out.write("parsing.vdb", [&](const fs::path& t) {
      writeVdb(t, {labels[0], labels[1], labels[2], tsdf.colorGrid()}, meta);
    });
    out.write("surface.ply", [&](const fs::path& t) { writePly(t, surface); });
    MeshPreviewOptions view;
    view.views = 4;
    const cv::Mat png = renderMeshPreview({&surface}, view);
    out.write("surface.png", [&](const fs::path& t) { writePng(t, png); });
    const cv::Mat slices = renderVolumeSlices(*distance, static_cast<float>(params.truncationM));
    out.write("slices.png", [&](const fs::path& t) { writePng(t, slices); });
    OrderedJson report;
    report["stage"] = "fuse";
    report["first_frame"] = range.first;
    report["frames"] = range.size();
    report["band_voxels"] = tsdf.voxelCount();
    report["deformation_nodes"] = deform ? deform->nodeCount() : 0;
    report["setup_s"] = setupS;
    report["extract_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - e0).count();
    report["surface_vertices"] = static_cast<int>(surface.vertices.size());
    report["per_frame"] = frames;
    out.writeJson("report.json", report);
  });
}
