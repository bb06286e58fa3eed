// simulcap-testscene: writes the procedural geometric test scene of datasets/testscene as
// an RGBD sequence with ground-truth labels. The demo's input until the synthetic human
// generator exists, and a small fast sequence for tests.

#include "base/Error.h"
#include "base/Log.h"
#include "io/PngIO.h"
#include "io/RgbdSequence.h"
#include "stage/Stage.h"
#include "testscene/TestScene.h"

using namespace simulcap;

int main(int argc, char** argv) {
  CommandSpec spec;
  spec.name = "testscene";
  spec.summary = "write the procedural test scene (three spheres over a floor) as an RGBD sequence";
  spec.description =
      "Ray-casts three coloured spheres (ground-truth labels upper cloth, lower cloth, skin) "
      "moving in front of a floor and a wall, adds Kinect axial depth noise "
      "sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m (Nguyen et al. 2012) unless --no-noise, drops "
      "depth at grazing incidence, and writes camera.json, color/, depth/ (millimetres), "
      "timestamps.txt, gt/labels/ and preview.png (a contact sheet of 4 frames). "
      "Deterministic in --seed; resumes an interrupted run.";
  spec.option("frames", "N", "number of frames", "60");
  spec.option("width", "PX", "image width (intrinsics scale with it)", "640");
  spec.option("height", "PX", "image height", "480");
  spec.option("fps", "HZ", "frame rate", "30");
  spec.flag("no-noise", "exact depth (only millimetre quantisation)");

  return runStage(argc, argv, spec, [](StageContext& ctx) {
    TestSceneSpec scene;
    scene.frames = ctx.args().intValue("frames");
    scene.fps = ctx.args().doubleValue("fps");
    scene.noise = !ctx.args().flag("no-noise");
    const int width = ctx.args().intValue("width"), height = ctx.args().intValue("height");
    if (scene.frames < 1) throw UsageError("--frames must be at least 1");
    if (width < 8 || height < 8) throw UsageError("--width and --height must be at least 8");
    if (!(scene.fps > 0)) throw UsageError("--fps must be positive");
    const double s = width / 640.0;  // keep the 640x480 field of view
    scene.camera = {width, height, 525.0 * s, 525.0 * s, (width - 1) / 2.0, (height - 1) / 2.0};

    CameraInfo camera;
    camera.intrinsics = scene.camera;
    camera.depthScale = 1000.0;
    camera.fps = scene.fps;

    StageOutput& out = ctx.openOutput({});
    RgbdSequenceWriter writer(out.sink(), camera);

    Progress progress("testscene frames", scene.frames);
    auto step = ctx.step("render");
    for (int i = 0; i < scene.frames; ++i) {
      if (writer.hasFrame(i) && out.has(rgbd_layout::gtLabelFile(i))) {
        progress.tick();
        continue;
      }
      const TestSceneFrame f =
          renderTestSceneFrame(scene, i, static_cast<std::uint32_t>(ctx.seed()));
      writer.writeGtLabels(i, f.labels);
      writer.writeFrame(i, f.color, f.depthMm);
      progress.tick();
    }
    std::vector<double> times(scene.frames);
    for (int i = 0; i < scene.frames; ++i) times[i] = i / scene.fps;
    writer.writeTimestamps(times);
    {
      auto step = ctx.step("preview");
      const RgbdSequence written = RgbdSequence::open(out.partialDir());
      const cv::Mat sheet =
          sequenceContactSheet(written, evenlySpacedFrames(written.frameCount(), 4), "testscene");
      out.write("preview.png", [&](const fs::path& tmp) { writePng(tmp, sheet); });
    }
  });
}
