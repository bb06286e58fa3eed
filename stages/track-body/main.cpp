// simulcap-track-body: the articulated body tracked through an RGBD sequence (paper
// Sec. 4.1, Eq. 1-2), first form: the body surface alone as the data surface.

#include <chrono>
#include <cstdio>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Log.h"
#include "body/BodyMesh.h"
#include "body/BodyModelIO.h"
#include "body/DefaultBody.h"
#include "body/Kinematics.h"
#include "io/JointTrack.h"
#include "io/PngIO.h"
#include "io/RgbdSequence.h"
#include "scene/FirstFrame.h"
#include "stage/Stage.h"
#include "track/TrackPreview.h"
#include "track/TrackingLoop.h"

using namespace simulcap;

int main(int argc, char** argv) {
  CommandSpec spec;
  spec.name = "track-body";
  spec.summary = "track the articulated body through an RGBD sequence";
  spec.description =
      "Per frame: the person mask (depth range, floor removed, largest depth component), "
      "the depth observation, and 6 ICP iterations of l_data E_data + l_behind E_behind + "
      "l_pri E_pri from a constant-velocity prediction, with an online failure check and a "
      "coarse-to-fine recovery (libcore/track/README.md). The first frame is fitted coarse "
      "to fine from the A-pose standing on the floor under the person, facing the camera, "
      "with the body's shape when the body has shape blend shapes (the embedded default body). "
      "Writes poses.json (world frame, first_frame), body.body (the body used, at the fitted "
      "shape), joints.json "
      "(main camera, the format of gt/joints.json), floor.json, frames.csv (per frame: each "
      "term, pairs, explained share, failures, milliseconds) and preview PNGs of the body over "
      "the depth. The loop's state is checkpointed every track.checkpoint_every frames: a "
      "killed run started again with the same arguments resumes to the same files.";
  spec.configSections = {"depth", "floor", "person", "track"};  // saved in stage.json
  spec.positional("SEQ", "the RGBD sequence folder");
  spec.option("body", "FILE.body", "body model (default: the generated default body)");
  spec.option("floor", "FILE.json", "floor.json of the run (default: found on the first frame)");
  spec.option("prior", "FILE.json", "pose prior (default: the shipped datasets/body/pose_prior.json)");
  spec.option("frames", "WHICH", "turnaround, performance or all", "all");

  return runStage(argc, argv, spec, [](StageContext& ctx) {
    const Arguments& a = ctx.args();
    const fs::path seqDir = a.positional(0);
    const RgbdSequence seq = RgbdSequence::open(seqDir);
    const FrameRange range = selectFrameRange(seq, a.value("frames"));
    const PinholeCamera& camera = seq.camera().intrinsics;
    const fs::path priorFile = a.given("prior") ? fs::path(a.value("prior")) : defaultPosePriorFile();
    std::vector<std::pair<std::string, fs::path>> inputs = {{"sequence", seqDir}, {"prior", priorFile}};
    for (const char* k : {"body", "floor"}) {
      if (a.given(k)) inputs.emplace_back(k, a.value(k));
    }
    const BodyModel model = a.given("body") ? readBodyModel(a.value("body")) : makeDefaultBody();
    const PosePrior prior = PosePrior::read(priorFile);
    const Config& config = ctx.config();
    const DepthParams depthParams = DepthParams::fromConfig(config);
    const PersonMaskParams maskParams = PersonMaskParams::fromConfig(config);
    const BodyTrackParams trackParams = BodyTrackParams::fromConfig(config);
    const TrackFailureParams failureParams = TrackFailureParams::fromConfig(config);

    // The floor and the world frame: given, or found on the first frame under the person.
    const cv::Mat firstDepth = seq.readDepthMetres(range.first);
    const WorldFrame world = a.given("floor") ? readWorldFrame(a.value("floor"))
                                              : findWorldFrame(firstDepth, camera, FloorParams::fromConfig(config),
                                                               maskParams, range.first,
                                                               seq.main().depthPath(range.first));

    StageOutput& out = ctx.openOutput(inputs);
    BodyTracker tracker(model, Eigen::VectorXd(), &prior, trackParams, camera);
    BodyTrackingLoop loop(tracker, failureParams);
    PoseSequence poses;
    poses.fps = seq.camera().fps > 0 ? seq.camera().fps : 30.0;
    poses.firstFrame = range.first;
    poses.source = seqDir.string();
    JointTrack joints;
    joints.names.assign(kJointNames.begin(), kJointNames.end());
    joints.firstFrame = range.first;
    std::vector<std::string> rows;  // frames.csv after its header
    const std::vector<int> previewFrames = [&] {
      std::vector<int> f;
      for (int i : evenlySpacedFrames(range.size(), 4)) f.push_back(range.first + i);
      return f;
    }();
    // Resume: the loop's state, the poses and the table rows up to the newest checkpoint.
    const int checkpointEvery = config.get<int>("track.checkpoint_every");
    if (checkpointEvery < 0) throw UsageError("config: track.checkpoint_every must be >= 0");
    const fs::path checkpoint = out.checkpointDir() / "track.json";
    int start = range.first;
    if (fs::is_regular_file(checkpoint)) {
      TrackingCheckpoint c = readTrackingCheckpoint(checkpoint);
      if (c.nextFrame <= range.first || c.nextFrame > range.end ||
          static_cast<int>(c.poses.size()) != c.nextFrame - range.first || c.rows.size() != c.poses.size()) {
        throw InputError(checkpoint, "does not match the frame range");
      }
      start = c.nextFrame;
      loop.restore(c.loop);
      if (!c.shape.empty()) {
        if (static_cast<int>(c.shape.size()) != model.shapeCount()) throw InputError(checkpoint, "shape does not match the body");
        tracker.setShape(Eigen::Map<const Eigen::VectorXd>(c.shape.data(), static_cast<Eigen::Index>(c.shape.size())));
      }
      rows = std::move(c.rows);
      poses.frames = std::move(c.poses);
      logInfo("track-body: resuming at frame " + std::to_string(start));
    }
    {
      auto step = ctx.step("track");
      Progress progress("track-body", range.size());
      progress.setDone(start - range.first);
      for (int f = start; f < range.end; ++f) {
        const auto t0 = std::chrono::steady_clock::now();
        const cv::Mat depth = f == range.first ? firstDepth : seq.readDepthMetres(f);
        PersonMask person;
        try {
          person = personMask(depth, camera, world.floor, maskParams);
        } catch (const std::runtime_error& e) {
          throw InputError(seq.main().depthPath(f), e.what());
        }
        const DepthObservation obs =
            makeDepthObservation(depth, person.mask, camera, world.worldToMain, depthParams);
        FrameTrackRecord rec;
        if (f == range.first) {  // the A-pose on the floor under the person, facing the camera
          const BodyTrackResult r = tracker.initialise(obs, failureParams.recoveryRounds + 2);
          loop.reset(r.pose);
          if (tracker.hasShapeSpace()) {
            std::string fitted;
            for (int c = 0; c < tracker.shape().size(); ++c) {
              char value[32];
              std::snprintf(value, sizeof value, " %+.2f", tracker.shape()[c]);
              fitted += " " + model.shapeNames[c] + value;
            }
            logInfo("track-body: shape fitted on frame " + std::to_string(f) + " (sd):" + fitted);
          }
          rec.energies = r.energies;
          rec.iterations = r.iterations;
        } else {
          rec = loop.step(f, obs);
        }
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        poses.frames.push_back(loop.pose());
        rec.frame = f;
        rows.push_back(frameTableRow(rec, ms));
        if (std::find(previewFrames.begin(), previewFrames.end(), f) != previewFrames.end()) {
          const cv::Mat png = trackPreview(depth, camera, world.worldToMain,
                                           posedBodyMesh(model, loop.pose(), tracker.shape()));
          out.write("preview_" + frameFileName(f, ".png"), [&](const fs::path& t) { writePng(t, png); });
        }
        if (checkpointEvery > 0 && (f - range.first + 1) % checkpointEvery == 0 && f + 1 < range.end) {
          const Eigen::VectorXd& beta = tracker.shape();
          writeTrackingCheckpoint(checkpoint, {f + 1, loop.state(), poses.frames, rows,
                                               std::vector<double>(beta.data(), beta.data() + beta.size())});
        }
        progress.tick();
      }
    }
    // The body used: the model at the shape fitted on the first frame (a personalised body,
    // its shape blend shapes zeroed), so poses.json moves body.body about its own joints.
    const BodyModel used = bodyAtShape(model, tracker.shape());
    poses.restJoints = bodyRestJoints(used);
    for (const BodyPose& pose : poses.frames) {  // the joints in main-camera coordinates
      std::array<Eigen::Vector3d, 24> main;
      const JointPositions w = posedJoints(*poses.restJoints, pose);
      for (int k = 0; k < kJointCount; ++k) {
        main[k] = world.worldToMain.topLeftCorner<3, 3>() * w[k] + world.worldToMain.topRightCorner<3, 1>();
      }
      joints.frames.push_back(main);
    }
    std::string csv = kFrameTableHeader;
    for (const std::string& row : rows) csv += row;
    logInfo("track-body: " + std::to_string(loop.failures()) + " failures, " +
            std::to_string(loop.recoveries()) + " recovered");
    out.write("poses.json", [&](const fs::path& t) { writePoseSequence(t, poses); });
    out.writeText("joints.json", jointTrackText(joints));
    out.write("body.body", [&](const fs::path& t) { writeBodyModel(t, used); });
    out.write("floor.json", [&](const fs::path& t) { writeWorldFrame(t, world); });
    out.writeText("frames.csv", csv);
  });
}
