// simulcap-fuse (part 1, issue 15): the canonical TSDF and parsing volume of the turn-around
// from given body poses (paper Sec. 3): every turn-around frame's depth, inside its person
// mask, fused into a band around the canonical body (libcore/volume/CanonicalTsdf.h), each
// voxel warped by the body's skinning; the parse labels and colours voted near the surface.

#include "base/Error.h"
#include "body/BodyModelIO.h"
#include "io/RgbdSequence.h"
#include "scene/WorldFrame.h"
#include "stage/Stage.h"
#include "volume/FuseStage.h"

using namespace simulcap;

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
    const fs::path seqDir = a.positional(0), posesFile = a.value("poses"), bodyFile = a.value("body");
    const RgbdSequence seq = RgbdSequence::open(seqDir);
    if (!seq.turnaround()) throw InputError(seqDir / "sequence.json", "no turn-around range");
    const FrameRange range = *seq.turnaround();
    FuseStageInputs in;
    in.parseDir = a.value("parse");
    in.world = readWorldFrame(a.value("floor"));
    in.model = readBodyModel(bodyFile);
    const PoseSequence poses = readPoseSequence(posesFile);
    requirePosesMatchBody(poses, bodyRestJoints(in.model), posesFile, bodyFile);
    if (poses.firstFrame > range.first || poses.firstFrame + static_cast<int>(poses.frames.size()) < range.end) {
      throw InputError(posesFile, "does not cover the turn-around, frames " + std::to_string(range.first) + "-" +
                                      std::to_string(range.end - 1));
    }
    in.turnPoses.assign(poses.frames.begin() + (range.first - poses.firstFrame),
                        poses.frames.begin() + (range.end - poses.firstFrame));
    in.provenance = {{"floor", a.value("floor")}, {"poses", posesFile}, {"body", bodyFile}};
    checkFuseInputs(seq, in, posesFile);
    runFuseStage(ctx, seq, seqDir, in);
  });
}
