// simulcap-eval <stage> RUN SEQ: a stage's artifact against the sequence's ground truth,
// written to RUN/eval/<stage>/ (report.json: the summary; frames.csv: per frame).

#include <algorithm>
#include <array>
#include <limits>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <opencv2/core.hpp>
#include <sstream>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Json.h"
#include "base/Log.h"
#include "body/BodyMesh.h"
#include "body/BodyModelIO.h"
#include "eval/JointError.h"
#include "eval/LabelIoU.h"
#include "eval/PointToMesh.h"
#include "eval/SurfaceSampling.h"
#include "eval/Visibility.h"
#include "mesh/MeshSection.h"
#include "mesh/Remesh.h"
#include "io/PlyIO.h"
#include "volume/BodyWarp.h"
#include "volume/ClothMotion.h"
#include "eval/TrackingMetrics.h"
#include "io/JointTrack.h"
#include "io/PngIO.h"
#include "io/RgbdSequence.h"
#include "render/MeshPreview.h"
#include "scene/WorldFrame.h"
#include "stage/Stage.h"

using namespace simulcap;

namespace {

struct Summary {
  double mean = 0, median = 0, max = 0;
};

Summary summarize(std::vector<double> v) {
  Summary s;
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= v.size();
  std::sort(v.begin(), v.end());
  s.median = v[v.size() / 2];
  s.max = v.back();
  return s;
}

OrderedJson summaryJson(const std::vector<double>& v) {
  const Summary s = summarize(v);
  return {{"frames", v.size()}, {"mean", s.mean}, {"median", s.median}, {"max", s.max}};
}

StageCommand trackBodyCommand() {
  CommandSpec spec;
  spec.name = "track-body";
  spec.summary = "joint errors and interpenetration of a track-body artifact";
  spec.description =
      "Reads RUN/track-body (poses.json, body.body, joints.json, floor.json) and the "
      "sequence's gt/joints.json and gt/depth (the depth before noise). Per frame: MPJPE and "
      "PA-MPJPE (mm) against gt/joints.json, the share of the posed body's vertices that "
      "project onto the person's clean depth (gt/labels > 0 where labels exist) and lie more "
      "than 1 cm in front of it, lost (MPJPE over "
      "100 mm); summarised over all frames, the turn-around and the performance, with the "
      "longest run of lost frames and the runs of more than 10 (unrecovered losses).";
  spec.positional("RUN", "the run folder (RUN/track-body is evaluated)");
  spec.positional("SEQ", "the sequence with its ground truth");
  return {spec, [](StageContext& ctx) {
            const fs::path run = ctx.args().positional(0), seqDir = ctx.args().positional(1);
            const fs::path art = run / "track-body";
            const RgbdSequence seq = RgbdSequence::open(seqDir);
            if (!seq.groundTruth().joints) {
              throw InputError(seqDir / "gt/joints.json", "missing: the evaluation needs ground truth");
            }
            const PoseSequence poses = readPoseSequence(art / "poses.json");
            const BodyModel body = readBodyModel(art / "body.body");
            requirePosesMatchBody(poses, bodyRestJoints(body), art / "poses.json", art / "body.body");
            const JointTrack joints = readJointTrack(art / "joints.json", seq.frameCount());
            const WorldFrame world = readWorldFrame(art / "floor.json");
            if (joints.frames.size() != poses.frames.size() || joints.firstFrame != poses.firstFrame) {
              throw InputError(art / "joints.json", "covers other frames than poses.json");
            }
            StageOutput& out = ctx.openOutput({{"run", art}, {"sequence", seqDir}});
            const PinholeCamera& k = seq.camera().intrinsics;
            std::vector<double> mp, pa, front, mpTurn, mpPerf;
            std::ostringstream csv;
            csv << "frame,mpjpe_mm,pa_mpjpe_mm,front_share,projected_vertices,lost\n";
            Progress progress("eval track-body", static_cast<int>(poses.frames.size()));
            for (std::size_t i = 0; i < poses.frames.size(); ++i) {
              const int f = poses.firstFrame + static_cast<int>(i);
              const JointSet a = toJointSet(joints.frames[i]), g = toJointSet(seq.gtJoints()[f]);
              mp.push_back(1e3 * mpjpe(a, g));
              pa.push_back(1e3 * paMpjpe(a, g));
              const TriMesh m = transformMesh(posedBodyMesh(body, poses.frames[i], Eigen::VectorXd()),
                                              world.worldToMain.cast<float>());
              std::vector<double> v;
              for (const Vec3f& p : m.vertices) v.insert(v.end(), {p.x(), p.y(), p.z()});
              const fs::path clean = seqDir / "gt/depth" / frameFileName(f, ".png");
              cv::Mat depth;
              readDepthPng(clean).convertTo(depth, CV_32F, 1.0 / seq.camera().depthScale);
              if (seq.groundTruth().labels) depth.setTo(0.0f, seq.readGtLabels(f) == 0);  // the person's
              int projected = 0;
              front.push_back(bodyFrontShare(v, depth, k, 0.01, &projected));
              if (seq.turnaround() && seq.turnaround()->contains(f)) mpTurn.push_back(mp.back());
              if (seq.performance() && seq.performance()->contains(f)) mpPerf.push_back(mp.back());
              char row[160];
              std::snprintf(row, sizeof row, "%d,%.3f,%.3f,%.5f,%d,%d\n", f, mp.back(), pa.back(),
                            front.back(), projected, mp.back() > 100.0 ? 1 : 0);
              csv << row;
              progress.tick();
            }
            const TrackLosses losses = trackLosses(mp);
            OrderedJson report;
            report["stage"] = "track-body";
            report["first_frame"] = poses.firstFrame;
            report["mpjpe_mm"] = summaryJson(mp);
            report["pa_mpjpe_mm"] = summaryJson(pa);
            report["front_share"] = summaryJson(front);
            report["mpjpe_mm_turnaround"] = summaryJson(mpTurn);
            report["mpjpe_mm_performance"] = summaryJson(mpPerf);
            report["lost_frames"] = losses.lostFrames;
            report["longest_lost_run"] = losses.longestRun;
            report["unrecovered_runs"] = losses.unrecoveredRuns;
            report["definitions"] =
                "MPJPE/PA-MPJPE: libcore/eval/JointError.h against gt/joints.json; front_share: "
                "vertices more than 1 cm in front of gt/depth among those projecting onto the "
                "person's pixels of it (gt/labels > 0); "
                "lost: MPJPE > 100 mm; unrecovered: more than 10 lost frames in a row";
            out.writeText("frames.csv", csv.str());
            out.writeJson("report.json", report);
            const Summary s = summarize(mp);
            std::printf("track-body: %zu frames, MPJPE mean %.1f median %.1f max %.1f mm, PA-MPJPE mean "
                        "%.1f mm, front share %.4f, %d lost, %d unrecovered runs\n",
                        mp.size(), s.mean, s.median, s.max, summarize(pa).mean, summarize(front).mean,
                        losses.lostFrames, losses.unrecoveredRuns);
          }};
}

StageCommand parseCommand() {
  CommandSpec spec;
  spec.name = "parse";
  spec.summary = "garment-label IoU of a parse artifact";
  spec.description =
      "Reads RUN/parse/labels/%06d.png and the sequence's gt/labels. Per frame, counted inside "
      "the ground-truth foreground (gt/labels > 0): the IoU of upper cloth, lower cloth and "
      "skin (a label in neither image that frame is left out of its mean); separately the "
      "person mask's IoU (labels > 0 against gt/labels > 0). Summarised over all frames, the "
      "turn-around and the performance.";
  spec.positional("RUN", "the run folder (RUN/parse is evaluated)");
  spec.positional("SEQ", "the sequence with its ground truth");
  return {spec, [](StageContext& ctx) {
            const fs::path run = ctx.args().positional(0), seqDir = ctx.args().positional(1);
            const fs::path art = run / "parse";
            const RgbdSequence seq = RgbdSequence::open(seqDir);
            if (!seq.groundTruth().labels) throw InputError(seqDir / "gt/labels", "missing: the evaluation needs ground truth");
            for (int f = 0; f < seq.frameCount(); ++f) {  // every frame present before anything is written
              const fs::path p = art / "labels" / frameFileName(f, ".png");
              if (!fs::is_regular_file(p)) throw InputError(p, "missing");
            }
            StageOutput& out = ctx.openOutput({{"run", art}, {"sequence", seqDir}});
            const char* names[] = {"upper", "lower", "skin"};
            std::vector<double> iou[3], person, iouTurn[3], iouPerf[3];
            std::ostringstream csv;
            csv << "frame,upper_iou,lower_iou,skin_iou,person_iou\n";
            Progress progress("eval parse", seq.frameCount());
            for (int f = 0; f < seq.frameCount(); ++f) {
              const fs::path p = art / "labels" / frameFileName(f, ".png");
              const cv::Mat pred = readLabelPng(p), gt = seq.readGtLabels(f);
              if (pred.size() != gt.size()) throw InputError(p, "size differs from gt/labels");
              const cv::Mat fg = gt > 0;
              cv::Mat inside(pred.size(), CV_8UC1, cv::Scalar(0));
              pred.copyTo(inside, fg);
              const LabelIoUResult r = labelIoU(inside, gt);
              char row[160];
              std::snprintf(row, sizeof row, "%d", f);
              std::string line = row;
              for (int l = 0; l < 3; ++l) {
                const double v = r.iouOf(l + 1);
                if (!std::isnan(v)) {
                  iou[l].push_back(v);
                  if (seq.turnaround() && seq.turnaround()->contains(f)) iouTurn[l].push_back(v);
                  if (seq.performance() && seq.performance()->contains(f)) iouPerf[l].push_back(v);
                }
                std::snprintf(row, sizeof row, ",%.5f", v);
                line += std::isnan(v) ? std::string(",") : std::string(row);
              }
              const double both = cv::countNonZero((pred > 0) & fg), either = cv::countNonZero((pred > 0) | fg);
              person.push_back(either > 0 ? both / either : 1.0);
              std::snprintf(row, sizeof row, ",%.5f\n", person.back());
              csv << line << row;
              progress.tick();
            }
            OrderedJson report;
            report["stage"] = "parse";
            for (int l = 0; l < 3; ++l) {
              OrderedJson j = summaryJson(iou[l]);
              j["min"] = iou[l].empty() ? 0.0 : *std::min_element(iou[l].begin(), iou[l].end());
              j["turnaround_mean"] = summarize(iouTurn[l]).mean;
              j["performance_mean"] = summarize(iouPerf[l]).mean;
              report["iou"][names[l]] = j;
            }
            OrderedJson pj = summaryJson(person);
            pj["min"] = person.empty() ? 0.0 : *std::min_element(person.begin(), person.end());
            report["person_iou"] = pj;
            report["definitions"] =
                "iou: per label inside gt/labels > 0 (libcore/eval/LabelIoU.h), frames where the label is "
                "in neither image left out; person_iou: labels > 0 against gt/labels > 0";
            out.writeText("frames.csv", csv.str());
            out.writeJson("report.json", report);
            std::printf("parse: %d frames, mean IoU upper %.3f lower %.3f skin %.3f, person mask %.3f\n",
                        seq.frameCount(), summarize(iou[0]).mean, summarize(iou[1]).mean, summarize(iou[2]).mean,
                        summarize(person).mean);
          }};
}

/// @brief The p-quantile of @p v (nearest rank).
double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * v.size()))];
}

/// @brief gt/body/info.json's world_to_main.
Eigen::Matrix4d gtWorldToMain(const fs::path& seqDir) {
  const fs::path file = seqDir / "gt/body/info.json";
  const std::vector<double> T = jsonField<std::vector<double>>(readJsonFile(file), "world_to_main", file);
  if (T.size() != 16) throw InputError(file, "\"world_to_main\" must hold 16 numbers");
  Eigen::Matrix4d worldToMain;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) worldToMain(r, c) = T[4 * r + c];
  return worldToMain;
}

/// @brief For each sample of the canonical @p mesh: in how many turn-around frames it is
/// visible at incidence under 70 degrees, the mesh moved rigidly with the true pelvis
/// (an approximation for limbs that move).
std::vector<int> turnaroundViews(const TriMesh& mesh, const SurfaceSamples& samples, const RgbdSequence& seq,
                                 const BodyModel& body, const PoseSequence& poses, const Eigen::Matrix4d& worldToMain,
                                 const std::string& what) {
  const FrameRange range = *seq.turnaround();
  std::vector<int> seen(samples.points.size(), 0);
  const JointPositions rest = bodyRestJoints(body);
  const PinholeCamera& k = seq.camera().intrinsics;
  Progress progress(what, range.size());
  for (int f = range.first; f < range.end; ++f) {
    const auto warps = relativeJointTransforms(rest, poses.frames[range.first], poses.frames[f], worldToMain);
    Eigen::Matrix4f M = Eigen::Matrix4f::Identity();
    M.topRows<3>() = warps[0].cast<float>();  // the pelvis
    const TriMesh moved = transformMesh(mesh, M);
    std::vector<Vec3f> points(samples.points.size());
    for (std::size_t i = 0; i < points.size(); ++i) points[i] = M.topLeftCorner<3, 3>() * samples.points[i] + M.topRightCorner<3, 1>();
    const std::vector<std::uint8_t> visible = visiblePoints(k, {&moved}, points, Eigen::Matrix4f::Identity());
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (!visible[i]) continue;
      const Vec3i& face = moved.faces[samples.faces[i]];
      const Vec3f n = (moved.vertices[face[1]] - moved.vertices[face[0]]).cross(moved.vertices[face[2]] - moved.vertices[face[0]]).normalized();
      if (n.dot(-points[i].normalized()) > std::cos(70.0 * M_PI / 180.0)) ++seen[i];
    }
    progress.tick();
  }
  return seen;
}

StageCommand fuseCommand() {
  CommandSpec spec;
  spec.name = "fuse";
  spec.summary = "accuracy and completeness of a fuse artifact's surface";
  spec.description =
      "Reads RUN/fuse/surface.ply and the sequence's gt/canonical/outer.ply (the closed outer "
      "envelope of the canonical dressed body) and gt/body (the true turn-around poses). "
      "Accuracy: the distance from 200,000 area-weighted samples of surface.ply to outer.ply "
      "(mean, median, 90th percentile, mm). Completeness: the share of 100,000 samples of "
      "outer.ply that lie within 1 cm of surface.ply, among those seen in at least 3 "
      "turn-around frames at incidence under 70 degrees (visible from the main camera, the "
      "envelope moved rigidly with the true pelvis: the turn-around holds the A-pose; an "
      "approximation for limbs that move). Both also by tenths of the envelope's height "
      "(by_height, band 0 at the top). Previews: accuracy.png (surface.ply coloured by its "
      "distance to outer.ply) and completeness.png (outer.ply by its distance to surface.ply), "
      "0 blue to 2 cm red, four views. With gt/mesh/, cloth_motion: per garment how far the true "
      "cloth moves off its first turn-around frame carried by the skinning (the part of the "
      "back, first seen later, that any skinning-warped fusion can place within 1 cm of the "
      "first frame's cloth).";
  spec.positional("RUN", "the run folder (RUN/fuse is evaluated)");
  spec.positional("SEQ", "the sequence with its ground truth");
  return {spec, [](StageContext& ctx) {
            const fs::path run = ctx.args().positional(0), seqDir = ctx.args().positional(1);
            const fs::path art = run / "fuse";
            const RgbdSequence seq = RgbdSequence::open(seqDir);
            const fs::path outerFile = seqDir / "gt/canonical/outer.ply";
            if (!fs::is_regular_file(outerFile)) {
              throw InputError(outerFile, "missing (a sequence from an older generator: generate it again)");
            }
            if (!seq.turnaround()) throw InputError(seqDir / "sequence.json", "no turn-around range");
            const TriMesh surface = readPly(art / "surface.ply"), outer = readPly(outerFile);
            if (surface.faces.empty()) throw InputError(art / "surface.ply", "no faces");
            const BodyModel body = readBodyModel(seqDir / "gt/body/model.body");
            const PoseSequence poses = readPoseSequence(seqDir / "gt/body/poses.json");
            const Eigen::Matrix4d worldToMain = gtWorldToMain(seqDir);
            StageOutput& out = ctx.openOutput({{"run", art}, {"sequence", seqDir}});
            const FrameRange range = *seq.turnaround();

            const SurfaceSamples fused = sampleSurface(surface, 200000, 1);
            const PointToMesh toOuter(outer), toSurface(surface);  // built once: outer.ply's tree takes seconds
            const std::vector<float> acc = toOuter.distances(fused.points);
            std::vector<double> accMm(acc.begin(), acc.end());
            for (double& d : accMm) d *= 1e3;

            const SurfaceSamples truth = sampleSurface(outer, 100000, 2);
            const std::vector<float> near = toSurface.distances(truth.points);
            const std::vector<int> seen = turnaroundViews(outer, truth, seq, body, poses, worldToMain, "eval fuse");
            const JointPositions rest = bodyRestJoints(body);
            int observable = 0, complete = 0;
            // By tenths of the envelope's height (canonical y points down: band 0 holds the head).
            float top = std::numeric_limits<float>::max(), bottom = -top;
            for (const Vec3f& v : outer.vertices) top = std::min(top, v.y()), bottom = std::max(bottom, v.y());
            const auto bandOf = [&](const Vec3f& p) {
              return std::clamp(static_cast<int>(10.0f * (p.y() - top) / (bottom - top)), 0, 9);
            };
            std::array<int, 10> bandObservable{}, bandComplete{}, bandSamples{};
            std::array<double, 10> bandError{};
            for (std::size_t i = 0; i < seen.size(); ++i) {
              if (seen[i] < 3) continue;
              ++observable;
              complete += near[i] < 0.01f;
              ++bandObservable[bandOf(truth.points[i])];
              bandComplete[bandOf(truth.points[i])] += near[i] < 0.01f;
            }
            for (std::size_t i = 0; i < fused.points.size(); ++i) {
              ++bandSamples[bandOf(fused.points[i])];
              bandError[bandOf(fused.points[i])] += accMm[i];
            }
            OrderedJson report;
            report["stage"] = "fuse";
            OrderedJson a = summaryJson(accMm);
            a["p90"] = quantile(accMm, 0.9);
            report["accuracy_mm"] = a;
            report["completeness"] = observable > 0 ? static_cast<double>(complete) / observable : 0.0;
            report["observable_share"] = static_cast<double>(observable) / seen.size();
            OrderedJson bands = OrderedJson::array();
            for (int b = 0; b < 10; ++b) {
              OrderedJson band;
              band["band"] = b;
              band["accuracy_mean_mm"] = bandSamples[b] ? bandError[b] / bandSamples[b] : 0.0;
              band["surface_samples"] = bandSamples[b];
              band["completeness"] = bandObservable[b] ? static_cast<double>(bandComplete[b]) / bandObservable[b] : 0.0;
              band["observable_samples"] = bandObservable[b];
              bands.push_back(band);
            }
            report["by_height"] = bands;
            // The ceiling the warp model leaves (gt/mesh/ present): how far the true garments
            // move off their first frame's state carried by the skinning.
            if (fs::is_directory(seqDir / "gt/mesh")) {
              const TriMesh body0 = readPly(seqDir / "gt/mesh" / frameFileName(range.first, "") / "body.ply");
              const std::vector<PointSkin> bodySkins = pointSkinsOf(body);
              if (bodySkins.size() != body0.vertices.size()) {
                throw InputError(seqDir / "gt/mesh" / frameFileName(range.first, "") / "body.ply",
                                 "has another vertex count than gt/body/model.body");
              }
              std::vector<std::vector<Eigen::Matrix<double, 3, 4>>> warps;
              for (int f = range.first; f < range.end; ++f)
                warps.push_back(relativeJointTransforms(rest, poses.frames[range.first], poses.frames[f], worldToMain));
              OrderedJson motion;
              for (const char* garment : {"upper", "lower"}) {
                std::vector<TriMesh> frames;
                for (int f = range.first; f < range.end; ++f)
                  frames.push_back(readPly(seqDir / "gt/mesh" / frameFileName(f, "") / (std::string(garment) + ".ply")));
                if (frames.front().vertices.empty()) continue;  // no such garment
                const ClothMotionStats m = measureClothMotion(frames, body0, bodySkins, warps, 0.01, 70.0);
                OrderedJson g;
                g["vertices"] = m.vertices;
                g["seen_at_first_frame"] = m.seenFirst;
                g["seen_later_only"] = m.seenLater;
                g["later_within_1cm_at_first_view"] = m.laterFirstViewWithin;
                g["later_within_1cm_at_best_view"] = m.laterBestViewWithin;
                g["median_offset_mm"] = quantile(m.medianMm, 0.5);
                g["max_frame_median_offset_mm"] = *std::max_element(m.medianMm.begin(), m.medianMm.end());
                g["max_frame_p90_offset_mm"] = *std::max_element(m.p90Mm.begin(), m.p90Mm.end());
                motion[garment] = g;
                std::printf("fuse: %s cloth moves off the skinning by a median %.1f mm (frame medians up to %.1f mm); of its "
                            "vertices first seen after frame %d, %.0f %% lie within 1 cm of the skinned first frame at their first view\n",
                            garment, g["median_offset_mm"].get<double>(), g["max_frame_median_offset_mm"].get<double>(),
                            range.first, 100.0 * m.laterFirstViewWithin);
              }
              report["cloth_motion"] = motion;
            }
            report["definitions"] =
                "accuracy_mm: surface.ply samples to gt/canonical/outer.ply; completeness: outer.ply samples "
                "within 1 cm of surface.ply among those seen at incidence under 70 degrees in at least 3 "
                "turn-around frames (the envelope moved rigidly with the true pelvis); observable_share: that "
                "subset's share of the samples; cloth_motion (gt/mesh/ present): per garment, each vertex of the "
                "first turn-around frame carried to each later frame by the skinning of its nearest body vertex, "
                "against the true cloth there, offset along the live normal, among the vertices facing the camera "
                "at incidence under 70 degrees: the median over frames of each frame's median, the largest frame "
                "median and 90th percentile, and of the vertices hidden at the first frame the share within 1 cm "
                "at their first and at their best view (what skinning-warped fusion can place where the first "
                "frame's cloth was)";
            out.writeJson("report.json", report);
            // Previews: the fused surface coloured by its distance to outer.ply, and outer.ply
            // by its distance to the fused surface (what fusion missed), 0 (blue) to 2 cm (red).
            MeshPreviewOptions view;
            view.views = 4;
            TriMesh shownSurface = surface, shownOuter = outer;
            shownSurface.colors = valueColors(toOuter.distances(surface.vertices), 0.0f, 0.02f);
            shownOuter.colors = valueColors(toSurface.distances(outer.vertices), 0.0f, 0.02f);
            const cv::Mat accuracyPng = renderMeshPreview({&shownSurface}, view);
            const cv::Mat missedPng = renderMeshPreview({&shownOuter}, view);
            out.write("accuracy.png", [&](const fs::path& t) { writePng(t, accuracyPng); });
            out.write("completeness.png", [&](const fs::path& t) { writePng(t, missedPng); });
            std::printf("fuse: accuracy mean %.2f median %.2f p90 %.2f mm, completeness %.3f (%d observable samples)\n",
                        summarize(accMm).mean, summarize(accMm).median, quantile(accMm, 0.9), report["completeness"].get<double>(),
                        observable);
          }};
}

StageCommand meshCommand() {
  CommandSpec spec;
  spec.name = "mesh";
  spec.summary = "accuracy, checks and leg separation of a mesh artifact";
  spec.description =
      "Reads RUN/mesh/dressed.ply and the sequence's gt/canonical/outer.ply. The checks of "
      "dressed.ply (closed, 2-manifold, one component, self-intersection, genus, edges within "
      "2 cm +- 30 %). Accuracy: 100k area samples of dressed.ply to outer.ply, over the samples "
      "seen at incidence under 70 degrees in at least 3 turn-around frames (as simulcap-eval "
      "fuse's completeness: the mesh moved rigidly with the true pelvis) and over all; the other "
      "way, 100k samples of outer.ply to dressed.ply over its seen part. Leg separation: the "
      "crotch is the highest section of outer.ply below the true pelvis joint (first turn-"
      "around frame) that cuts two closed loops within 25 cm of the pelvis's vertical (the legs; "
      "the hands hang farther out), in 5 mm steps; the section of dressed.ply 5 cm below it "
      "must cut two such loops. Preview accuracy.png: dressed.ply coloured by its distance "
      "to outer.ply, 0 blue to 2 cm red.";
  spec.positional("RUN", "the run folder (RUN/mesh is evaluated)");
  spec.positional("SEQ", "the sequence with its ground truth");
  return {spec, [](StageContext& ctx) {
            const fs::path run = ctx.args().positional(0), seqDir = ctx.args().positional(1);
            const fs::path art = run / "mesh";
            const RgbdSequence seq = RgbdSequence::open(seqDir);
            const fs::path outerFile = seqDir / "gt/canonical/outer.ply";
            if (!fs::is_regular_file(outerFile)) {
              throw InputError(outerFile, "missing (a sequence from an older generator: generate it again)");
            }
            if (!seq.turnaround()) throw InputError(seqDir / "sequence.json", "no turn-around range");
            const TriMesh dressed = readPly(art / "dressed.ply"), outer = readPly(outerFile);
            if (dressed.faces.empty()) throw InputError(art / "dressed.ply", "no faces");
            const BodyModel body = readBodyModel(seqDir / "gt/body/model.body");
            const PoseSequence poses = readPoseSequence(seqDir / "gt/body/poses.json");
            const Eigen::Matrix4d worldToMain = gtWorldToMain(seqDir);
            const JointTrack joints = readJointTrack(seqDir / "gt/joints.json", seq.frameCount());
            const FrameRange range = *seq.turnaround();
            if (range.first < joints.firstFrame || range.first >= joints.firstFrame + static_cast<int>(joints.frames.size()))
              throw InputError(seqDir / "gt/joints.json", "does not cover the first turn-around frame");
            StageOutput& out = ctx.openOutput({{"run", art}, {"sequence", seqDir}});
            const MeshReport checks = meshReport(dressed, 0.02, 0.3, true);

            const SurfaceSamples mine = sampleSurface(dressed, 100000, 1), truth = sampleSurface(outer, 100000, 2);
            const PointToMesh toOuter(outer), toDressed(dressed);
            const std::vector<float> d2o = toOuter.distances(mine.points), o2d = toDressed.distances(truth.points);
            const std::vector<int> mineSeen = turnaroundViews(dressed, mine, seq, body, poses, worldToMain, "eval mesh (dressed)");
            const std::vector<int> truthSeen = turnaroundViews(outer, truth, seq, body, poses, worldToMain, "eval mesh (outer)");
            std::vector<double> seenMm, allMm, backMm;
            for (std::size_t i = 0; i < d2o.size(); ++i) {
              allMm.push_back(1e3 * d2o[i]);
              if (mineSeen[i] >= 3) seenMm.push_back(1e3 * d2o[i]);
            }
            for (std::size_t i = 0; i < o2d.size(); ++i)
              if (truthSeen[i] >= 3) backMm.push_back(1e3 * o2d[i]);

            // Leg separation (canonical camera y points down).
            const Eigen::Vector3d pelvis = joints.frames[range.first - joints.firstFrame][0];
            // Outermost closed loops near the pelvis's vertical: outer.ply's clothes leave
            // nested loops (the shell's inner faces, the body in the gap).
            auto inside = [](const Vec3f& q, const std::vector<Vec3f>& poly) {  // x-z parity
              bool in = false;
              for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
                if ((poly[i].z() > q.z()) != (poly[j].z() > q.z()) &&
                    q.x() < (poly[j].x() - poly[i].x()) * (q.z() - poly[i].z()) / (poly[j].z() - poly[i].z()) + poly[i].x())
                  in = !in;
              }
              return in;
            };
            auto legLoops = [&](const TriMesh& m, float y) {
              std::vector<bool> closed;
              const auto loops = planeSectionLoops(m, 1, y, &closed);
              std::vector<std::size_t> near;
              for (std::size_t l = 0; l < loops.size(); ++l) {
                if (!closed[l] || loops[l].size() < 3) continue;
                double perimeter = 0;
                for (std::size_t i = 0; i < loops[l].size(); ++i) perimeter += (loops[l][i] - loops[l][(i + 1) % loops[l].size()]).norm();
                if (perimeter < 0.1) continue;  // fragments, not a leg
                Vec3f c = Vec3f::Zero();
                for (const Vec3f& p : loops[l]) c += p;
                c /= static_cast<float>(loops[l].size());
                if (std::hypot(c.x() - pelvis.x(), c.z() - pelvis.z()) < 0.25) near.push_back(l);
              }
              int n = 0;
              for (std::size_t a : near) {
                bool nested = false;
                for (std::size_t b : near) nested = nested || (a != b && inside(loops[a][0], loops[b]));
                n += !nested;
              }
              return n;
            };
            // The crotch of the true dressed body: the highest section of outer.ply below the
            // pelvis whose outermost loops are two legs (the trousers' crotch, below the body's).
            float bottom = -std::numeric_limits<float>::max();
            for (const Vec3f& v : outer.vertices) bottom = std::max(bottom, v.y());
            float crotch = std::numeric_limits<float>::quiet_NaN();
            // Two legs for 2 cm on (the hem of a shirt over the trousers can leave two
            // loops for a section or two higher up).
            // Each 5 mm section of outer.ply (3M faces) is cut once.
            std::vector<int> loopsAt;
            auto outerLegsAt = [&](std::size_t step) {
              while (loopsAt.size() <= step) loopsAt.push_back(legLoops(outer, static_cast<float>(pelvis.y()) + 0.005f * loopsAt.size()));
              return loopsAt[step];
            };
            for (std::size_t step = 0; pelvis.y() + 0.005 * step < bottom && std::isnan(crotch); ++step) {
              bool legs = true;
              for (std::size_t k = 0; k <= 4 && legs; ++k) legs = outerLegsAt(step + k) >= 2;
              if (legs) crotch = static_cast<float>(pelvis.y()) + 0.005f * step;
            }
            if (std::isnan(crotch)) throw InputError(outerFile, "no section below the pelvis cuts two leg loops");
            const int dressedLegs = legLoops(dressed, crotch + 0.05f), outerLegs = legLoops(outer, crotch + 0.05f);

            OrderedJson report;
            report["stage"] = "mesh";
            report["checks"] = meshReportJson(checks);
            OrderedJson a = summaryJson(seenMm);
            a["p90"] = quantile(seenMm, 0.9);
            report["accuracy_seen_mm"] = a;
            OrderedJson all = summaryJson(allMm);
            all["p90"] = quantile(allMm, 0.9);
            report["accuracy_all_mm"] = all;
            OrderedJson back = summaryJson(backMm);
            back["p90"] = quantile(backMm, 0.9);
            report["outer_to_dressed_seen_mm"] = back;
            report["seen_share"] = static_cast<double>(seenMm.size()) / allMm.size();
            OrderedJson legs;
            legs["crotch_y_m"] = crotch;
            legs["section_y_m"] = crotch + 0.05f;
            legs["dressed_leg_loops"] = dressedLegs;
            legs["outer_leg_loops"] = outerLegs;
            legs["separated"] = dressedLegs == 2;
            report["legs"] = legs;
            report["definitions"] =
                "accuracy_seen_mm: dressed.ply samples to gt/canonical/outer.ply among those seen at incidence "
                "under 70 degrees in at least 3 turn-around frames (the mesh moved rigidly with the true "
                "pelvis); accuracy_all_mm: every sample; outer_to_dressed_seen_mm: outer.ply's seen samples to "
                "dressed.ply; legs: outermost closed loops of at least 10 cm within 25 cm of the pelvis's "
                "vertical cut 5 cm below the crotch (the first section of outer.ply below the pelvis with "
                "two)";
            out.writeJson("report.json", report);
            MeshPreviewOptions view;
            view.views = 4;
            TriMesh shown = dressed;
            shown.colors = valueColors(toOuter.distances(dressed.vertices), 0.0f, 0.02f);
            const cv::Mat png = renderMeshPreview({&shown}, view);
            out.write("accuracy.png", [&](const fs::path& t) { writePng(t, png); });
            std::printf("mesh: %s, genus %d, %.0f %% of edges within 2 cm +- 30 %%; accuracy (seen) mean %.2f p90 %.2f mm, "
                        "all %.2f mm, outer to dressed %.2f mm; %d leg loops 5 cm below the crotch\n",
                        checks.problem().empty() ? "closed manifold" : checks.problem().c_str(), checks.genus,
                        100 * checks.edgeShareWithin, summarize(seenMm).mean, quantile(seenMm, 0.9), summarize(allMm).mean,
                        summarize(backMm).mean, dressedLegs);
          }};
}

}  // namespace

int main(int argc, char** argv) {
  // Without --output a report goes to RUN/eval/<stage>/.
  std::vector<char*> args(argv, argv + argc);
  std::string output;
  const bool given = std::any_of(args.begin(), args.end(), [](const char* a) { return !std::strcmp(a, "--output"); });
  if (!given && argc >= 3 && argv[1][0] != '-') {
    for (int i = 2; i < argc; ++i) {
      if (argv[i][0] != '-') {
        output = (fs::path(argv[i]) / "eval" / argv[1]).string();
        break;
      }
    }
    if (!output.empty()) {
      static char flag[] = "--output";
      args.push_back(flag);
      args.push_back(output.data());
    }
  }
  return runStageCommands(static_cast<int>(args.size()), args.data(), "eval",
                          "compare a stage's artifact with the ground truth", {trackBodyCommand(), parseCommand(), fuseCommand(), meshCommand()});
}
