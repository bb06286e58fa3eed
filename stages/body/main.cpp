// simulcap-body: the body model's command line. Export a body at a shape and pose to PLY
// and to an animatable skinned glTF, write the default body, convert a BVH clip into a
// pose sequence, fit the pose prior to motion capture, draw the gallery of a body.

#include <sstream>

#include "base/Error.h"
#include "base/Log.h"
#include "body/BodyGallery.h"
#include "body/BodyMesh.h"
#include "body/BodyModelIO.h"
#include "body/DefaultBody.h"
#include "body/PosePrior.h"
#include "body/Retarget.h"
#include "garment/GarmentPreview.h"
#include "io/GlbIO.h"
#include "io/PlyIO.h"
#include "io/PngIO.h"
#include "stage/Stage.h"

using namespace simulcap;

namespace {

void addBodyOption(CommandSpec& spec) {
  spec.option("body", "FILE.body", "body model file (default: the generated default body)");
}

BodyModel loadBody(const StageContext& ctx) {
  const std::string file = ctx.args().value("body");
  if (file.empty()) {
    logInfo("generating the default body");
    return makeDefaultBody();
  }
  return readBodyModel(file);
}

/// @brief "--shape a,b,c": the first coefficients, the rest 0.
Eigen::VectorXd parseShape(const std::string& text, int count) {
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(count);
  if (text.empty()) return beta;
  std::stringstream ss(text);
  std::string item;
  int i = 0;
  while (std::getline(ss, item, ',')) {
    if (i >= count) {
      throw UsageError("--shape has more than the model's " + std::to_string(count) + " coefficients");
    }
    try {
      std::size_t used = 0;
      beta[i] = std::stod(item, &used);
      if (used != item.size() || !std::isfinite(beta[i])) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw UsageError("--shape: \"" + item + "\" is not a number");
    }
    ++i;
  }
  return beta;
}

/// @brief Rest joints of @p model at @p beta (the regressor applied to the shaped template).
JointPositions restJoints(const BodyModel& model, const Eigen::VectorXd& beta) {
  JointPositions j;
  for (int k = 0; k < kJointCount; ++k) {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (const auto& [v, w] : model.jointRegressor[k]) {
      Eigen::Vector3d x = model.templateVertices[v].cast<double>();
      if (beta.size() > 0) {
        x += (model.shapeDirs.middleRows(3 * v, 3).cast<double>() * beta);
      }
      p += w * x;
    }
    j[k] = p;
  }
  return j;
}

double lowestRestY(const BodyModel& model) {
  double lo = 1e9;
  for (const Vec3f& v : model.templateVertices) lo = std::min(lo, static_cast<double>(v.y()));
  return lo;
}

PoseSequence importClip(const fs::path& bvh, const BodyModel& model, const Eigen::VectorXd& beta,
                        double fps, const std::string& mapFile) {
  RetargetOptions options;
  options.targetFps = fps;
  options.restFloorY = lowestRestY(model);
  if (!mapFile.empty()) options.nameMap = readNameMap(mapFile);
  return importBvh(bvh, restJoints(model, beta), options);
}

/// @brief A skinned glTF of @p model (body frame = glTF frame), animated by @p poses.
GlbScene skinnedScene(const BodyModel& model, const Eigen::VectorXd& beta,
                      const PoseSequence* poses) {
  GlbScene scene;
  scene.frame = GlbScene::Frame::kGltf;
  GlbMesh mesh;
  mesh.name = "body";
  mesh.mesh = posedBodyMesh(model, BodyPose(), beta);
  for (int i = 0; i < model.vertexCount(); ++i) {
    std::array<std::uint16_t, 4> j{};
    std::array<float, 4> w{};
    for (int s = 0; s < kMaxInfluences; ++s) {
      j[s] = static_cast<std::uint16_t>(model.skinJoints[i][s]);
      w[s] = model.skinWeights[i][s];
    }
    mesh.joints.push_back(j);
    mesh.weights.push_back(w);
  }
  scene.meshes.push_back(std::move(mesh));
  const JointPositions rest = restJoints(model, beta);
  for (int k = 0; k < kJointCount; ++k) {
    scene.skin.jointNames.push_back(kJointNames[k]);
    scene.skin.parents.push_back(kJointParents[k]);
    scene.skin.restJoints.push_back(rest[k].cast<float>());
  }
  if (poses && !poses->frames.empty()) {
    GlbAnimation anim;
    anim.name = poses->source.empty() ? "motion" : fs::path(poses->source).stem().string();
    anim.fps = poses->fps;
    anim.frameCount = static_cast<int>(poses->frames.size());
    for (const BodyPose& p : poses->frames) {
      std::vector<Vec3f> r;
      for (int k = 0; k < kJointCount; ++k) r.push_back(p.rotations[k].cast<float>());
      anim.rotations.push_back(r);
      anim.rootTranslations.push_back(p.translation.cast<float>());
    }
    scene.animations.push_back(std::move(anim));
  }
  return scene;
}

void writePreview(StageOutput& out, const std::vector<TriMesh>& meshes) {
  const cv::Mat picture = bodyTurntable(meshes);
  out.write("preview.png", [&](const fs::path& tmp) { writePng(tmp, picture); });
}

// ---- commands ----------------------------------------------------------------------

StageCommand makeDefaultCommand() {
  CommandSpec spec;
  spec.name = "make-default";
  spec.summary = "generate the embedded default body and write it as a .body file";
  spec.description =
      "Writes default.body (the model: template, 10 shape blend shapes, joint regressor, "
      "skinning weights, body parts; format in libcore/body/README.md), rest.ply (the mean "
      "shape in the T-pose rest) and preview.png (A-pose turntables of the mean, then -2 and "
      "+2 sd of height, then of weight).";
  return {spec, [](StageContext& ctx) {
            StageOutput& out = ctx.openOutput({});
            BodyModel model;
            {
              auto step = ctx.step("generate");
              model = makeDefaultBody();
            }
            out.write("default.body", [&](const fs::path& tmp) { writeBodyModel(tmp, model); });
            const TriMesh rest = posedBodyMesh(model, BodyPose());
            out.write("rest.ply", [&](const fs::path& tmp) { writePly(tmp, rest); });
            std::vector<TriMesh> shown = {posedBodyMesh(model, aPose())};
            for (int c : {0, 1}) {
              for (double s : {-2.0, 2.0}) {
                Eigen::VectorXd beta = Eigen::VectorXd::Zero(model.shapeCount());
                beta[c] = s;
                shown.push_back(posedBodyMesh(model, aPose(), beta));
              }
            }
            writePreview(out, shown);
            logInfo(std::to_string(model.vertexCount()) + " vertices, " +
                    std::to_string(model.faces.size()) + " faces, " +
                    std::to_string(model.shapeCount()) + " shape coefficients");
          }};
}

StageCommand exportCommand() {
  CommandSpec spec;
  spec.name = "export";
  spec.summary = "export a body at a shape and pose to PLY and a skinned, animated .glb";
  spec.description =
      "The pose is the rest T-pose, frame --frame of a pose sequence (--poses), or frame "
      "--frame of a BVH clip (--bvh, retargeted onto the body). Writes body.ply (that pose, "
      "body frame: y up, metres), body.glb (skinned glTF with the whole sequence as an "
      "animation when --poses or --bvh is given) and preview.png.";
  addBodyOption(spec);
  spec.option("shape", "B1,B2,...", "shape coefficients (the rest are 0)");
  spec.option("poses", "FILE.json", "pose sequence (simulcap-body convert-bvh writes one)");
  spec.option("bvh", "CLIP.bvh", "motion capture clip to retarget onto the body");
  spec.option("map", "FILE.json", "joint name map for a non-CMU BVH ({\"smpl_joint\": \"bvh_joint\"})");
  spec.option("fps", "HZ", "rate of the retargeted clip", "30");
  spec.option("frame", "N", "frame of the sequence to export as body.ply", "0");
  return {spec, [](StageContext& ctx) {
            const Arguments& a = ctx.args();
            if (a.given("poses") && a.given("bvh")) throw UsageError("give --poses or --bvh, not both");
            std::vector<std::pair<std::string, fs::path>> inputs;
            for (const char* k : {"body", "poses", "bvh", "map"}) {
              if (a.given(k)) inputs.emplace_back(k, a.value(k));
            }
            const BodyModel model = loadBody(ctx);
            const Eigen::VectorXd beta = parseShape(a.value("shape"), model.shapeCount());
            PoseSequence poses;
            bool animated = false;
            if (a.given("poses")) {
              poses = readPoseSequence(a.value("poses"));
              requirePosesMatchBody(poses, bodyRestJoints(model, beta), a.value("poses"),
                                    a.given("body") ? a.value("body") : "the default body");
              animated = true;
            } else if (a.given("bvh")) {
              poses = importClip(a.value("bvh"), model, beta, a.doubleValue("fps"), a.value("map"));
              animated = true;
            }
            const int frame = a.intValue("frame");
            BodyPose pose;
            if (animated) {
              if (frame < 0 || frame >= static_cast<int>(poses.frames.size())) {
                throw UsageError("--frame " + std::to_string(frame) + " is outside the " +
                                 std::to_string(poses.frames.size()) + " frames");
              }
              pose = poses.frames[frame];
            } else if (frame != 0) {
              throw UsageError("--frame needs --poses or --bvh");
            }
            StageOutput& out = ctx.openOutput(inputs);
            const TriMesh posed = posedBodyMesh(model, pose, beta);
            out.write("body.ply", [&](const fs::path& tmp) { writePly(tmp, posed); });
            const GlbScene scene = skinnedScene(model, beta, animated ? &poses : nullptr);
            out.write("body.glb", [&](const fs::path& tmp) { writeGlb(tmp, scene); });
            writePreview(out, {posed});
          }};
}

StageCommand convertBvhCommand() {
  CommandSpec spec;
  spec.name = "convert-bvh";
  spec.summary = "retarget a BVH clip onto the body into a pose sequence";
  spec.description =
      "Reads any BVH (CMU's MotionBuilder- and 3ds Max-friendly conversions are recognised; "
      "other files need --map), drops a synthetic T-pose first frame, converts units, "
      "resamples to --fps, retargets onto the body's rest skeleton (rest alignment per limb "
      "joint, root scaled by leg length, motion put on the floor y = 0) and writes "
      "poses.json and preview.png (the body at a few frames).";
  spec.positional("CLIP.bvh", "the motion capture clip");
  addBodyOption(spec);
  spec.option("shape", "B1,B2,...", "shape coefficients of the target body");
  spec.option("map", "FILE.json", "joint name map for a non-CMU BVH");
  spec.option("fps", "HZ", "output rate", "30");
  return {spec, [](StageContext& ctx) {
            const Arguments& a = ctx.args();
            const fs::path clip = a.positional(0);
            std::vector<std::pair<std::string, fs::path>> inputs = {{"bvh", clip}};
            for (const char* k : {"body", "map"}) {
              if (a.given(k)) inputs.emplace_back(k, a.value(k));
            }
            const BodyModel model = loadBody(ctx);
            const Eigen::VectorXd beta = parseShape(a.value("shape"), model.shapeCount());
            PoseSequence poses = importClip(clip, model, beta, a.doubleValue("fps"), a.value("map"));
            poses.restJoints = bodyRestJoints(model, beta);  // the body these poses move
            StageOutput& out = ctx.openOutput(inputs);
            out.write("poses.json", [&](const fs::path& tmp) { writePoseSequence(tmp, poses); });
            std::vector<TriMesh> shown;
            const int n = static_cast<int>(poses.frames.size());
            for (int i = 0; i < 3 && n > 0; ++i) {
              BodyPose p = poses.frames[(n - 1) * i / 2];
              p.translation = Eigen::Vector3d::Zero();  // keep every picture centred
              shown.push_back(posedBodyMesh(model, p, beta));
            }
            writePreview(out, shown);
            logInfo(std::to_string(n) + " frames at " + std::to_string(poses.fps) + " Hz");
          }};
}

StageCommand fitPriorCommand() {
  CommandSpec spec;
  spec.name = "fit-prior";
  spec.summary = "fit the Gaussian-mixture pose prior to motion capture clips";
  spec.description =
      "Retargets every --bvh clip onto the body, takes every --stride-th frame, fits a "
      "regularised Gaussian mixture over the rotations of the prior joints (all but pelvis "
      "and hands), and validates it leave-one-clip-out against random rotations. Writes "
      "pose_prior.json and validation.json.";
  spec.repeatedOption("bvh", "CLIP.bvh", "a motion capture clip (at least 2)");
  addBodyOption(spec);
  spec.option("fps", "HZ", "rate the clips are resampled to before sampling", "30");
  spec.option("stride", "N", "use every N-th frame", "2");
  spec.option("components", "K", "mixture components", "8");
  spec.option("shrinkage", "A", "covariance shrinkage towards the diagonal", "0.3");
  return {spec, [](StageContext& ctx) {
            const Arguments& a = ctx.args();
            const auto& clips = a.values("bvh");
            if (clips.size() < 2) throw UsageError("fit-prior needs at least two --bvh clips");
            std::vector<std::pair<std::string, fs::path>> inputs;
            for (std::size_t i = 0; i < clips.size(); ++i) {
              inputs.emplace_back("bvh" + std::to_string(i), clips[i]);
            }
            if (a.given("body")) inputs.emplace_back("body", a.value("body"));
            const BodyModel model = loadBody(ctx);
            std::vector<PoseSequence> sequences;
            for (const auto& c : clips) {
              sequences.push_back(importClip(c, model, {}, a.doubleValue("fps"), ""));
              sequences.back().source = fs::path(c).filename().string();
            }
            PosePriorFitOptions options;
            options.components = a.intValue("components");
            options.shrinkage = a.doubleValue("shrinkage");
            options.seed = static_cast<unsigned>(ctx.seed() + 1);
            if (options.components < 1) throw UsageError("--components must be >= 1");
            if (!(options.shrinkage >= 0 && options.shrinkage <= 1)) {
              throw UsageError("--shrinkage must be in [0, 1]");
            }
            const int stride = a.intValue("stride");
            const std::vector<int> joints = PosePrior::defaultJoints();
            StageOutput& out = ctx.openOutput(inputs);
            PosePrior prior;
            {
              auto step = ctx.step("fit");
              prior = PosePrior::fit(posePriorSamples(sequences, joints, stride), joints, options);
            }
            out.write("pose_prior.json", [&](const fs::path& tmp) { prior.write(tmp); });
            OrderedJson report = OrderedJson::array();
            {
              auto step = ctx.step("validate");
              for (const PosePriorFold& f : leaveOneClipOut(sequences, joints, stride, options)) {
                report.push_back({{"held_out", f.heldOut},
                                  {"frames", f.frames},
                                  {"median_energy_held_out", f.medianHeldOut},
                                  {"median_energy_random", f.medianRandom},
                                  {"fraction_worse_than_random_median", f.worseThanRandom}});
                logInfo("held out " + f.heldOut + ": median energy " +
                        std::to_string(f.medianHeldOut) + " vs random " +
                        std::to_string(f.medianRandom));
              }
            }
            out.writeJson("validation.json", report);
          }};
}

StageCommand galleryCommand() {
  CommandSpec spec;
  spec.name = "gallery";
  spec.summary = "pictures of a body: poses, parts, every shape coefficient, weights, close-ups";
  spec.description =
      "Writes one PNG (four views) per picture of libcore/body/BodyGallery.h: mean_tpose, "
      "mean_parts, mean_apose, mean_walk, <coefficient>_plus2 and _minus2 for every shape "
      "coefficient (A-pose), weights_<joint> for ten joints (red = weight 0.25 or more), "
      "closeup_<place> for nine close-ups, and garments.png (the garment types on the "
      "body's rest pose).";
  addBodyOption(spec);
  return {spec, [](StageContext& ctx) {
            std::vector<std::pair<std::string, fs::path>> inputs;
            if (ctx.args().given("body")) inputs.emplace_back("body", ctx.args().value("body"));
            const BodyModel model = loadBody(ctx);
            StageOutput& out = ctx.openOutput(inputs);
            const std::vector<std::string> names = bodyGalleryNames(model);
            int done = 0;
            {
              auto step = ctx.step("body");
              bodyGallery(model, [&](const std::string& name, const cv::Mat& image) {
                out.write(name + ".png", [&](const fs::path& tmp) { writePng(tmp, image); });
                logInfo("picture " + std::to_string(++done) + " of " +
                        std::to_string(names.size() + 1) + ": " + name + ".png");
              });
            }
            auto step = ctx.step("garments");
            const cv::Mat garments = garmentSetsPicture(model);
            out.write("garments.png", [&](const fs::path& tmp) { writePng(tmp, garments); });
          }};
}

}  // namespace

int main(int argc, char** argv) {
  return runStageCommands(argc, argv, "body",
                          "the body model: export, default body, BVH retargeting, pose prior, "
                          "gallery",
                          {makeDefaultCommand(), exportCommand(), convertBvhCommand(),
                           fitPriorCommand(), galleryCommand()});
}
