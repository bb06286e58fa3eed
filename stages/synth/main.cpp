// simulcap-synth: writes a synthetic RGBD sequence of a clothed person (turn-around in
// A-pose, then a performance) with ground truth, in the layout of datasets/README.md. The
// project's embedded default input and its measuring stick (datasets/synth/README.md).

#include <cstring>
#include <fstream>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Log.h"
#include "body/BodyModelIO.h"
#include "body/DefaultBody.h"
#include "io/PlyIO.h"
#include "io/PngIO.h"
#include "io/RgbdSequence.h"
#include "stage/Stage.h"
#include "volume/Envelope.h"
#include "synth/SynthSequence.h"

using namespace simulcap;

namespace {

std::string frameName(const char* folder, int frame, const char* ext) {
  return std::string(folder) + "/" + frameFileName(frame, ext);
}

/// The files of one frame; a frame is done when all exist.
std::vector<std::string> frameFiles(int i) {
  return {frameName("color", i, ".png"),        frameName("depth", i, ".png"),
          frameName("reference/back/color", i, ".png"),
          frameName("reference/back/depth", i, ".png"),
          rgbd_layout::gtLabelFile(i),            rgbd_layout::gtMeshFile(i, "body"),
          rgbd_layout::gtMeshFile(i, "upper"),    rgbd_layout::gtMeshFile(i, "lower"),
          frameName("gt/depth", i, ".png"),       frameName("gt/reference/back/depth", i, ".png")};
}

/// Clean depth (metres, float) as millimetre PNG (the sensor's quantisation, no noise).
cv::Mat cleanDepthMm(const cv::Mat& depthM, double scale) {
  cv::Mat out(depthM.size(), CV_16UC1);
  for (int y = 0; y < depthM.rows; ++y) {
    for (int x = 0; x < depthM.cols; ++x) {
      const double z = depthM.at<float>(y, x) * scale;
      out.at<std::uint16_t>(y, x) =
          static_cast<std::uint16_t>(z > 0.0 && z < 65535.0 ? std::lround(z) : 0);
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CommandSpec spec;
  spec.name = "synth";
  spec.summary = "generate a synthetic RGBD sequence of a clothed person with ground truth";
  spec.description =
      "A body (the pipeline's model at a random shape, perturbed off the model) wearing an "
      "upper and a lower garment turns around once in A-pose, then performs (built-in "
      "procedural motion, or a BVH clip with --motion). The garments are simulated on the "
      "moving body with the ground-truth cloth settings (finer mesh, XPBD, their own "
      "material). Renders a Kinect-like main camera (Nguyen et al. 2012 noise) and a "
      "reference camera behind the subject, and writes camera.json, color/, depth/, "
      "timestamps.txt, sequence.json, reference/back/, gt/ (joints.json, mesh/, labels/, "
      "clean depth, canonical/ (body, upper, lower, all: their concatenation, outer: the closed envelope), the body and poses) and preview.png. Presets: "
      "configs/synth/*.jsonc. Deterministic in --seed; resumes an interrupted run.";
  spec.presetFolder = "synth";
  spec.option("motion", "FILE.bvh", "performance from this BVH clip (sets synth.motion)");
  spec.option("body", "MODEL.body",
              "the pipeline's body model (project format, libcore/body/README.md); default: "
              "the built-in default body");
  spec.configSections = {"synth", "sensor", "cloth"};

  return runStage(argc, argv, spec, [](StageContext& ctx) {
    Config config = ctx.config();
    std::vector<std::pair<std::string, fs::path>> inputs;
    if (ctx.args().given("motion")) {
      const fs::path clip = ctx.args().value("motion");
      config.set("synth.motion=\"" + clip.string() + "\"");
    }
    const SynthSpec synthSpec = SynthSpec::fromConfig(config);
    if (synthSpec.motion != "procedural") inputs.emplace_back("motion", synthSpec.motion);
    BodyModel pipelineBody;
    if (ctx.args().given("body")) {
      const fs::path file = ctx.args().value("body");
      inputs.emplace_back("body", file);
      pipelineBody = readBodyModel(file);  // InputError naming the file
    } else {
      auto step = ctx.step("default body");
      pipelineBody = makeDefaultBody();
    }
    SynthGenerator gen = [&] {
      auto step = ctx.step("prepare");
      return SynthGenerator(synthSpec, pipelineBody, static_cast<std::uint32_t>(ctx.seed()));
    }();
    const int n = gen.frameCount();
    logInfo("synth: " + std::to_string(n) + " frames (" + std::to_string(gen.turnaroundFrames()) +
            " turn-around), " + std::to_string(gen.clothVertexCount()) + " cloth vertices");

    StageOutput& out = ctx.openOutput(inputs);
    CameraInfo camera;
    camera.intrinsics = synthSpec.camera;
    camera.depthScale = synthSpec.sensor.depth_scale;
    camera.fps = synthSpec.fps;
    RgbdSequenceWriter writer(out.sink(), camera);
    CameraInfo back = camera;
    back.T_main_from_cam = gen.mainFromBack();
    writer.writeReferenceCamera("back", back);

    // Resume: the first frame not completely written, and the newest checkpoint before it.
    int firstMissing = n;
    for (int i = 0; i < n; ++i) {
      bool done = true;
      for (const std::string& f : frameFiles(i)) done = done && out.has(f);
      if (!done) {
        firstMissing = i;
        break;
      }
    }
    const fs::path checkpoints = out.checkpointDir();
    int resumeFrom = -1;
    for (int c = firstMissing - 1; c >= 0 && firstMissing < n; --c) {
      if (fs::is_regular_file(checkpoints / ("cloth_" + std::to_string(c) + ".bin"))) {
        resumeFrom = c;
        break;
      }
    }
    if (firstMissing < n) {
      auto step = ctx.step("simulate and render");
      if (resumeFrom >= 0) {
        gen.restoreState(resumeFrom,
                         readFloatFile(checkpoints / ("cloth_" + std::to_string(resumeFrom) + ".bin")));
        logInfo("synth: resuming after frame " + std::to_string(resumeFrom));
      } else {
        auto s = ctx.step("dress and settle");
        gen.start();
      }
      Progress progress("synth frames", n);
      progress.setDone(gen.currentFrame());
      long pushed = 0;
      int pushedFrames = 0;
      const int simulatedFrom = gen.currentFrame();
      for (int i = gen.currentFrame(); i < n; ++i) {
        if (i > gen.currentFrame()) {
          gen.advance();
          pushed += gen.pushedLastFrame();
          pushedFrames += gen.pushedLastFrame() > 0 ? 1 : 0;
        }
        if (i >= firstMissing) {
          const SynthScene scene = gen.scene();
          const SynthImages im = gen.render(scene);
          writer.writeReferenceFrame("back", i, im.backSensor.depth, im.backSensor.color);
          writer.writeGtLabels(i, im.main.labels);
          out.write(rgbd_layout::gtMeshFile(i, "body"), [&](const fs::path& t) { writePly(t, scene.body); });
          out.write(rgbd_layout::gtMeshFile(i, "upper"), [&](const fs::path& t) { writePly(t, scene.upper); });
          out.write(rgbd_layout::gtMeshFile(i, "lower"), [&](const fs::path& t) { writePly(t, scene.lower); });
          out.write(frameName("gt/depth", i, ".png"), [&](const fs::path& t) {
            writePng(t, cleanDepthMm(im.main.depthM, camera.depthScale));
          });
          out.write(frameName("gt/reference/back/depth", i, ".png"), [&](const fs::path& t) {
            writePng(t, cleanDepthMm(im.back.depthM, camera.depthScale));
          });
          if (i == 0) {  // the canonical frame: the first turn-around frame, A-pose
            TriMesh dressed = scene.body;
            appendMesh(dressed, scene.upper);
            appendMesh(dressed, scene.lower);
            out.write("gt/canonical/body.ply", [&](const fs::path& t) { writePly(t, scene.body); });
            out.write("gt/canonical/upper.ply", [&](const fs::path& t) { writePly(t, scene.upper); });
            out.write("gt/canonical/lower.ply", [&](const fs::path& t) { writePly(t, scene.lower); });
            out.write("gt/canonical/all.ply", [&](const fs::path& t) { writePly(t, dressed); });
            const TriMesh outer = dressedEnvelope(scene.body, {&scene.upper, &scene.lower},
                                                  synthSpec.outerThicknessM, synthSpec.outerVoxelM);
            out.write("gt/canonical/outer.ply", [&](const fs::path& t) { writePly(t, outer); });
          }
          writer.writeFrame(i, im.mainSensor.color, im.mainSensor.depth);
        }
        if (i % synthSpec.checkpointEvery == 0 && i + 1 < n) {
          writeFloatFile(checkpoints / ("cloth_" + std::to_string(i) + ".bin"), gen.saveState());
        }
        progress.tick();
      }
      logInfo("synth: the ground-truth fail-safe put " + std::to_string(pushed) +
              " cloth vertices back out of the body, in " + std::to_string(pushedFrames) +
              " of " + std::to_string(n - 1 - simulatedFrom) + " simulated frames");
    }

    // Whole-sequence files (cheap; rewritten on resume).
    std::vector<double> times(n);
    for (int i = 0; i < n; ++i) times[i] = i / synthSpec.fps;
    writer.writeTimestamps(times);
    writer.writeRanges(FrameRange{0, gen.turnaroundFrames()}, FrameRange{gen.turnaroundFrames(), n});
    std::vector<std::string> names(kJointNames.begin(), kJointNames.end());
    std::vector<std::array<Eigen::Vector3d, 24>> joints(n);
    for (int i = 0; i < n; ++i) {
      const JointPositions j = gen.joints(i);
      std::copy(j.begin(), j.end(), joints[i].begin());
    }
    writer.writeGtJoints(names, joints);
    out.write("gt/body/model.body", [&](const fs::path& t) { writeBodyModel(t, gen.groundTruthBody()); });
    out.write("gt/body/poses.json", [&](const fs::path& t) { writePoseSequence(t, gen.poses()); });
    {
      OrderedJson info;
      info["note"] =
          "The ground-truth body: the pipeline's model at shape 'drawn_shape', then perturbed "
          "off the model (model.body holds the result, used at shape 0; poses.json its pose "
          "per frame, for that body only). The world frame is the floor frame: y up, floor "
          "y = 0, origin under the pelvis at frame 0, +z towards the main camera; "
          "world_to_main maps it to the main camera.";
      info["drawn_shape"] = std::vector<double>(gen.drawnShape().data(),
                                                gen.drawnShape().data() + gen.drawnShape().size());
      const BodyPerturbationInfo& p = gen.perturbationInfo();
      info["perturbation"] = {{"surface_rms_m", p.surfaceRms}, {"surface_max_m", p.surfaceMax},
                              {"proportion_rms_m", p.proportionRms}, {"total_rms_m", p.totalRms},
                              {"total_max_m", p.totalMax}};
      const Eigen::Matrix4f& T = gen.mainCamera().worldToCamera;
      std::vector<double> rows;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) rows.push_back(T(r, c));
      info["world_to_main"] = rows;
      info["cloth_vertices"] = gen.clothVertexCount();
      out.writeJson("gt/body/info.json", info);
    }
    {
      auto step = ctx.step("preview");
      const RgbdSequence written = RgbdSequence::open(out.partialDir());
      const cv::Mat sheet =
          sequenceContactSheet(written, evenlySpacedFrames(written.frameCount(), 6), "synth");
      out.write("preview.png", [&](const fs::path& tmp) { writePng(tmp, sheet); });
    }
  });
}
