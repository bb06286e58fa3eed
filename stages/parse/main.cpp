// simulcap-parse: garment labels for every frame (paper Sec. 3): the body-part prior of the
// first turn-around frame (the tracker's first-frame fit), the K-means colour model inside
// its firm regions, and every frame classified by colour alone inside the person mask.

#include <chrono>
#include <algorithm>
#include <cstdio>
#include <opencv2/core.hpp>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Json.h"
#include "base/Log.h"
#include "body/BodyModelIO.h"
#include "body/DefaultBody.h"
#include "body/PosePrior.h"
#include "image/Colorize.h"
#include "image/ContactSheet.h"
#include "io/PngIO.h"
#include "io/RgbdSequence.h"
#include "parse/ColorModel.h"
#include "parse/GarmentLabels.h"
#include "scene/FirstFrame.h"
#include "stage/Stage.h"
#include "track/BodyTracker.h"
#include "track/TrackingLoop.h"

using namespace simulcap;

int main(int argc, char** argv) {
  CommandSpec spec;
  spec.name = "parse";
  spec.summary = "garment labels for every frame from a first-frame colour model";
  spec.description =
      "On the first turn-around frame: the floor and person mask, the body tracker's "
      "first-frame fit (the A-pose on the floor facing the camera, with the body's shape), "
      "rendered into a part image. Its firm parts give the labels where no garment can "
      "differ (torso: upper cloth; thighs: lower cloth; head, neck, hands, feet: skin); "
      "K-means in L*a*b* inside each gives that label's colour clusters (outliers dropped), "
      "saved as colors.json. Every frame is then labelled by colour alone inside its person "
      "mask, with a majority filter as the clean-up (libcore/parse/README.md). Writes "
      "labels/%06d.png (0 background, 1 upper, 2 lower, 3 skin: the palette of gt/labels), "
      "colors.json, floor.json (later stages take it with --floor), report.json (label "
      "fractions per frame, frames per second), prior.png and sheet.png. Frames already "
      "written by a killed run are kept when it is started again with the same arguments.";
  spec.configSections = {"depth", "floor", "person", "track", "parse"};
  spec.positional("SEQ", "the RGBD sequence folder (with colour)");
  spec.option("floor", "FILE.json", "floor.json of the run (default: found on the first frame)");
  spec.option("body", "FILE.body", "body model of the prior (default: the generated default body)");

  return runStage(argc, argv, spec, [](StageContext& ctx) {
    const Arguments& a = ctx.args();
    const fs::path seqDir = a.positional(0);
    const RgbdSequence seq = RgbdSequence::open(seqDir);
    const int first = seq.turnaround() ? seq.turnaround()->first : 0;
    const PinholeCamera& camera = seq.camera().intrinsics;
    std::vector<std::pair<std::string, fs::path>> inputs = {{"sequence", seqDir}};
    for (const char* k : {"floor", "body"}) {
      if (a.given(k)) inputs.emplace_back(k, a.value(k));
    }
    const Config& config = ctx.config();
    const PersonMaskParams maskParams = PersonMaskParams::fromConfig(config);
    const DepthParams depthParams = DepthParams::fromConfig(config);
    const ColorModelParams colorParams = ColorModelParams::fromConfig(config);
    const int erodePx = config.get<int>("parse.erode_px");
    const int cleanup = config.get<int>("parse.cleanup_radius");
    if (erodePx < 0 || cleanup < 0) throw UsageError("config: parse.erode_px and parse.cleanup_radius must be >= 0");
    const BodyModel model = a.given("body") ? readBodyModel(a.value("body")) : makeDefaultBody();

    const cv::Mat firstDepth = seq.readDepthMetres(first);
    const WorldFrame world = a.given("floor") ? readWorldFrame(a.value("floor"))
                                              : findWorldFrame(firstDepth, camera, FloorParams::fromConfig(config),
                                                               maskParams, first, seq.main().depthPath(first));
    auto maskOf = [&](const cv::Mat& depth, int f) {
      try {
        return personMask(depth, camera, world.floor, maskParams).mask;
      } catch (const std::runtime_error& e) {
        throw InputError(seq.main().depthPath(f), e.what());
      }
    };

    // The prior and the colour model, from the first frame.
    const cv::Mat firstMask = maskOf(firstDepth, first);
    const cv::Mat firstColor = seq.readColor(first);
    const auto t0 = std::chrono::steady_clock::now();
    const PosePrior posePrior = PosePrior::read(defaultPosePriorFile());
    const BodyTrackParams trackParams = BodyTrackParams::fromConfig(config);
    BodyTracker tracker(model, Eigen::VectorXd(), &posePrior, trackParams, camera);
    const DepthObservation obs = makeDepthObservation(firstDepth, firstMask, camera, world.worldToMain, depthParams);
    const TrackFailureParams failure = TrackFailureParams::fromConfig(config);
    const BodyTrackResult fitted = tracker.initialise(obs, failure.recoveryRounds + 2);
    if (fitted.energies.explainedShare < failure.explainedShare) {
      throw InputError(seq.main().depthPath(first),
                       "no person found: the body fitted to this frame explains " +
                           std::to_string(static_cast<int>(100 * fitted.energies.explainedShare)) +
                           " % of the depth in the person mask (track.failure_explained_share: " +
                           std::to_string(static_cast<int>(100 * failure.explainedShare)) + " %)");
    }
    const auto t1 = std::chrono::steady_clock::now();
    const cv::Mat parts = renderPartImage(model, tracker.shape(), fitted.pose, camera, world.worldToMain);
    const cv::Mat prior = firmPrior(parts, firstMask, erodePx);
    GarmentColorModel colors;
    try {
      colors = GarmentColorModel::fit(firstColor, prior, colorParams, static_cast<unsigned>(ctx.seed()));
    } catch (const std::runtime_error& e) {
      throw InputError(seq.main().colorPath(first), e.what());
    }

    const auto t2 = std::chrono::steady_clock::now();
    StageOutput& out = ctx.openOutput(inputs);
    out.writeJson("colors.json", colors.toJson());
    out.write("floor.json", [&](const fs::path& t) { writeWorldFrame(t, world); });
    {
      cv::Mat priorView = colorizeLabels(prior);
      priorView.setTo(cv::Scalar(110, 110, 110), prior == kLabelUndecided);  // by colour: grey
      std::vector<SheetCell> cells = {{firstColor, "colour, frame " + std::to_string(first)},
                                      {colorizeParts(parts), "the fitted body's parts", true},
                                      {priorView, "prior (grey: by colour)", true}};
      ContactSheetOptions o;
      o.columns = 3;
      o.thumbWidth = 320, o.thumbHeight = 240;
      const cv::Mat png = composeContactSheet(cells, o);
      out.write("prior.png", [&](const fs::path& t) { writePng(t, png); });
    }

    // Every frame by colour alone; frames a killed run wrote are kept (the same bytes).
    OrderedJson frames = OrderedJson::array();
    const std::vector<int> sheetFrames = evenlySpacedFrames(seq.frameCount(), 8);
    std::vector<SheetCell> sheet;
    double classifySeconds = 0;
    int classified = 0;
    {
      auto step = ctx.step("classify");
      Progress progress("parse", seq.frameCount());
      for (int f = 0; f < seq.frameCount(); ++f) {
        const std::string rel = "labels/" + frameFileName(f, ".png");
        cv::Mat labels;
        if (out.has(rel)) {
          labels = readLabelPng(out.path(rel));
        } else {
          const cv::Mat depth = f == first ? firstDepth : seq.readDepthMetres(f);
          const cv::Mat color = f == first ? firstColor : seq.readColor(f);
          const cv::Mat mask = maskOf(depth, f);
          const auto t0 = std::chrono::steady_clock::now();
          labels = majorityFilter(colors.classify(color, mask), mask, cleanup);
          classifySeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          ++classified;
          out.write(rel, [&](const fs::path& t) { writePng(t, labels); });
        }
        frames.push_back(labelFractions(labels, f));
        if (std::find(sheetFrames.begin(), sheetFrames.end(), f) != sheetFrames.end()) {
          sheet.push_back({colorizeLabels(labels), "frame " + std::to_string(f), true});
        }
        progress.tick();
      }
    }
    OrderedJson report;
    report["stage"] = "parse";
    report["first_frame"] = first;
    report["frames"] = seq.frameCount();
    report["classified_now"] = classified;
    report["classify_frames_per_s"] = classified > 0 ? classified / classifySeconds : 0.0;
    report["first_frame_s"] = {{"body_fit", std::chrono::duration<double>(t1 - t0).count()},
                               {"prior_and_color_model", std::chrono::duration<double>(t2 - t1).count()}};
    report["note"] = "label fractions of each frame's person pixels; frames per second of the colour "
                     "classification and clean-up alone (no I/O, no person mask), this run's frames; the "
                     "first frame's body fit (the tracker's initialisation) and prior plus colour model";
    report["per_frame"] = frames;
    out.writeJson("report.json", report);
    ContactSheetOptions o;
    o.title = "parse: labels (1 upper, 2 lower, 3 skin)";
    const cv::Mat png = composeContactSheet(sheet, o);
    out.write("sheet.png", [&](const fs::path& t) { writePng(t, png); });
  });
}
