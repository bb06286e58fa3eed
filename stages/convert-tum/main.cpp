// simulcap-convert-tum: converts a TUM RGB-D benchmark folder into the project's RGBD
// sequence layout (datasets/README.md). Depth values are copied unchanged (depth_scale
// 5000), colour is re-encoded, timestamps.txt holds the depth timestamps.

#include <cmath>

#include "base/Error.h"
#include "base/Log.h"
#include "io/PngIO.h"
#include "io/RgbdSequence.h"
#include "io/TumImport.h"
#include "stage/Stage.h"

using namespace simulcap;

namespace {

/// @brief Intrinsics from --preset, then any of --fx --fy --cx --cy given.
PinholeCamera intrinsicsFromArgs(const Arguments& args) {
  const std::string preset = args.value("preset");
  const auto k = tumPreset(preset);
  if (!k) throw UsageError("--preset must be ros, fr1, fr2 or fr3, not \"" + preset + "\"");
  PinholeCamera cam = *k;
  for (const auto& [name, field] : {std::pair{"fx", &cam.fx}, std::pair{"fy", &cam.fy},
                                    std::pair{"cx", &cam.cx}, std::pair{"cy", &cam.cy}}) {
    if (args.given(name)) *field = args.doubleValue(name);
  }
  return cam;
}

}  // namespace

int main(int argc, char** argv) {
  CommandSpec spec;
  spec.name = "convert-tum";
  spec.summary = "convert a TUM RGB-D folder into an RGBD sequence";
  spec.description =
      "Reads TUM_DIR (rgb.txt and depth.txt with rgb/ and depth/ PNGs, or an associations.txt "
      "/ associate.txt with lines \"t_rgb rgb/x.png t_depth depth/y.png\"), pairs colour and "
      "depth by nearest timestamp like TUM's associate.py, and writes the sequence layout of "
      "datasets/README.md into --output: depth copied unchanged with depth_scale 5000, "
      "timestamps.txt from the depth times, fps from the median frame interval. Intrinsics: "
      "--preset (ros = 525/525/319.5/239.5, TUM's advice for its pre-registered depth; fr1, "
      "fr2, fr3 = TUM's colour calibrations, distortion not modelled), then --fx --fy --cx "
      "--cy override single values. Also writes preview.png, a contact sheet of 4 frames. "
      "Resumes an interrupted run.";
  spec.positional("TUM_DIR", "the TUM RGB-D folder");
  spec.option("max-dt", "S", "largest rgb/depth timestamp difference of a pair, seconds", "0.02");
  spec.option("associations", "FILE", "use this associations file instead of rgb.txt + depth.txt");
  spec.option("preset", "NAME", "intrinsics preset: ros, fr1, fr2, fr3", "ros");
  spec.option("fx", "PX", "focal length x (default from --preset: 525)");
  spec.option("fy", "PX", "focal length y (default from --preset: 525)");
  spec.option("cx", "PX", "principal point x (default from --preset: 319.5)");
  spec.option("cy", "PX", "principal point y (default from --preset: 239.5)");

  return runStage(argc, argv, spec, [](StageContext& ctx) {
    const fs::path tumDir = ctx.args().positional(0);
    const double maxDt = ctx.args().doubleValue("max-dt");
    if (!(maxDt > 0)) throw UsageError("--max-dt must be positive");
    PinholeCamera intrinsics = intrinsicsFromArgs(ctx.args());
    const fs::path assoc = ctx.args().value("associations");

    const TumFolder tum = openTumFolder(tumDir, maxDt, assoc);
    logInfo("TUM folder " + tumDir.string() + ": " + std::to_string(tum.frames.size()) +
            " frames from " + tum.source +
            (tum.source == "rgb.txt + depth.txt"
                 ? " (" + std::to_string(tum.unmatchedDepth) + " depth and " +
                       std::to_string(tum.unmatchedRgb) + " colour images unmatched)"
                 : std::string()));
    const cv::Size size = tumImageSize(tum);
    const bool allGiven = ctx.args().given("fx") && ctx.args().given("fy") &&
                          ctx.args().given("cx") && ctx.args().given("cy");
    if (size != cv::Size(640, 480) && !allGiven) {
      logWarning("the --preset intrinsics are for 640x480 images, these are " +
                 std::to_string(size.width) + "x" + std::to_string(size.height) +
                 "; pass --fx --fy --cx --cy for them");
    }
    intrinsics.width = size.width;
    intrinsics.height = size.height;
    if (const std::string p = intrinsics.problem(); !p.empty())
      throw UsageError("intrinsics: " + p);

    CameraInfo camera;
    camera.intrinsics = intrinsics;
    camera.depthScale = kTumDepthScale;
    camera.fps = tumFrameRate(tum);

    std::vector<std::pair<std::string, fs::path>> inputs = {{"tum", tumDir}};
    if (!assoc.empty()) inputs.emplace_back("associations", assoc);
    StageOutput& out = ctx.openOutput(inputs);
    RgbdSequenceWriter writer(out.sink(), camera);
    {
      auto step = ctx.step("convert");
      importTum(tum, writer);
    }
    {
      auto step = ctx.step("preview");
      const RgbdSequence written = RgbdSequence::open(out.partialDir());
      const cv::Mat sheet =
          sequenceContactSheet(written, evenlySpacedFrames(written.frameCount(), 4),
                               "TUM " + fs::weakly_canonical(tumDir).filename().string());
      out.write("preview.png", [&](const fs::path& tmp) { writePng(tmp, sheet); });
    }
  });
}
