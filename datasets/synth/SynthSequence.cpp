#include "synth/SynthSequence.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "base/Error.h"
#include "base/Log.h"
#include "body/BodyModelIO.h"
#include "body/Retarget.h"
#include "body/Skinning.h"
#include "config/Config.h"

namespace simulcap {

namespace {

Vec3f albedoFrom(const Config& c, const std::string& key) {
  const OrderedJson j = c.get<OrderedJson>(key);
  if (!j.is_array() || j.size() != 3) throw UsageError("config: " + key + " must be [r, g, b]");
  Vec3f v;
  for (int k = 0; k < 3; ++k) {
    if (!j[k].is_number()) throw UsageError("config: " + key + " must hold three numbers");
    v[k] = j[k].get<float>();
    if (!(v[k] >= 0.0f && v[k] <= 1.0f)) {
      throw UsageError("config: " + key + " components must be in [0, 1]");
    }
  }
  return v;
}

GarmentType garmentFrom(const Config& c, const std::string& key, bool upper) {
  const std::string name = c.get<std::string>(key);
  const std::vector<GarmentType> allowed =
      upper ? std::vector<GarmentType>{GarmentType::kTShirt, GarmentType::kLongSleeve}
            : std::vector<GarmentType>{GarmentType::kTrousers, GarmentType::kShorts,
                                       GarmentType::kSkirt};
  std::string names;
  for (GarmentType t : allowed) {
    if (name == garmentTypeName(t)) return t;
    names += (names.empty() ? "" : ", ") + std::string(garmentTypeName(t));
  }
  throw UsageError("config key \"" + key + "\": unknown " + (upper ? "upper" : "lower") +
                   " garment \"" + name + "\" (expected " + names + ")");
}

void positive(double v, const std::string& key) {
  if (!(v > 0.0) || !std::isfinite(v)) throw UsageError("config: " + key + " must be > 0");
}

}  // namespace

SynthSpec SynthSpec::fromConfig(const Config& c) {
  SynthSpec s;
  s.fps = c.get<double>("synth.fps");
  s.turnaroundS = c.get<double>("synth.turnaround_s");
  s.aPoseDeg = c.get<double>("synth.a_pose_deg");
  s.legAbductionDeg = c.get<double>("synth.leg_abduction_deg");
  s.performanceS = c.get<double>("synth.performance_s");
  s.blendS = c.get<double>("synth.blend_s");
  s.motion = c.get<std::string>("synth.motion");
  s.clipStartS = c.get<double>("synth.clip_start_s");
  positive(s.fps, "synth.fps");
  positive(s.turnaroundS, "synth.turnaround_s");
  positive(s.performanceS, "synth.performance_s");
  if (!(s.blendS >= 0.0)) throw UsageError("config: synth.blend_s must be >= 0");
  if (!(s.clipStartS >= 0.0)) throw UsageError("config: synth.clip_start_s must be >= 0");
  if (!(s.aPoseDeg >= 0.0 && s.aPoseDeg <= 80.0)) {
    throw UsageError("config: synth.a_pose_deg must be in [0, 80]");
  }
  if (!(s.legAbductionDeg >= 0.0 && s.legAbductionDeg <= 30.0)) {
    throw UsageError("config: synth.leg_abduction_deg must be in [0, 30]");
  }
  s.cloth.upper = garmentFrom(c, "synth.upper", true);
  s.cloth.lower = garmentFrom(c, "synth.lower", false);
  s.upperAlbedo = albedoFrom(c, "synth.upper_albedo");
  s.lowerAlbedo = albedoFrom(c, "synth.lower_albedo");
  s.skinAlbedo = albedoFrom(c, "synth.skin_albedo");
  s.patternContrast = c.get<float>("synth.pattern_contrast");
  s.patternPeriodM = c.get<float>("synth.pattern_period_m");
  if (!(s.patternContrast >= 0.0f && s.patternContrast <= 1.0f)) {
    throw UsageError("config: synth.pattern_contrast must be in [0, 1]");
  }
  positive(s.patternPeriodM, "synth.pattern_period_m");
  s.shapeRangeSd = c.get<double>("synth.shape_range_sd");
  if (!(s.shapeRangeSd >= 0.0 && s.shapeRangeSd <= 3.0)) {
    throw UsageError("config: synth.shape_range_sd must be in [0, 3]");
  }
  s.perturbation.surfaceRms = c.get<double>("synth.surface_rms_m");
  s.perturbation.surfaceMax = c.get<double>("synth.surface_max_m");
  s.perturbation.proportionScale = c.get<double>("synth.proportion_scale");
  s.perturbation.torsoScale = s.perturbation.proportionScale;
  if (!(s.perturbation.surfaceRms >= 0.0 && s.perturbation.surfaceMax >= s.perturbation.surfaceRms)) {
    throw UsageError("config: synth.surface_rms_m must be >= 0 and <= synth.surface_max_m");
  }
  const int width = c.get<int>("synth.camera.width"), height = c.get<int>("synth.camera.height");
  if (width < 16 || height < 16) throw UsageError("config: synth.camera width/height must be >= 16");
  s.camera = PinholeCamera{width, height, c.get<double>("synth.camera.fx"),
                           c.get<double>("synth.camera.fy"), c.get<double>("synth.camera.cx"),
                           c.get<double>("synth.camera.cy")};
  positive(s.camera.fx, "synth.camera.fx");
  positive(s.camera.fy, "synth.camera.fy");
  s.cameraDistanceM = c.get<float>("synth.camera.distance_m");
  s.cameraHeightM = c.get<float>("synth.camera.height_m");
  s.targetHeightM = c.get<float>("synth.camera.target_height_m");
  positive(s.cameraDistanceM, "synth.camera.distance_m");

  // Ground-truth cloth: the capture's shared constants, the generator's own material,
  // resolution and integrator.
  ClothParams p = ClothParams::fromConfig(c);
  p.material = "ground_truth";
  p.stretchK = c.get<float>("synth.gt_cloth.stretch_k");
  p.torsionW = c.get<float>("synth.gt_cloth.torsion_w");
  const std::string integrator = c.get<std::string>("synth.gt_cloth.integrator");
  if (integrator == integratorName(ClothIntegrator::kXpbd)) {
    p.integrator = ClothIntegrator::kXpbd;
  } else if (integrator == integratorName(ClothIntegrator::kSymplecticEuler)) {
    p.integrator = ClothIntegrator::kSymplecticEuler;
  } else {
    throw UsageError("config key \"synth.gt_cloth.integrator\": unknown value \"" + integrator +
                     "\" (expected xpbd or symplectic_euler)");
  }
  p.stepsPerFrame = c.get<int>("synth.gt_cloth.steps_per_frame");
  if (p.stepsPerFrame < 1) throw UsageError("config: synth.gt_cloth.steps_per_frame must be >= 1");
  p.dt = static_cast<float>(1.0 / (s.fps * p.stepsPerFrame));
  p.xpbdSubsteps = c.get<int>("synth.gt_cloth.xpbd_substeps");
  p.xpbdIterations = c.get<int>("synth.gt_cloth.xpbd_iterations");
  if (const std::string problem = p.validate(); !problem.empty()) {
    throw UsageError("config (synth.gt_cloth): " + problem);
  }
  s.cloth.params = p;
  s.cloth.edgeM = c.get<double>("synth.gt_cloth.edge_m");
  if (!(s.cloth.edgeM >= 0.005 && s.cloth.edgeM <= 0.05)) {
    throw UsageError("config: synth.gt_cloth.edge_m must be in [0.005, 0.05]");
  }
  s.cloth.collision = BodyCollisionParams::fromConfig(c);
  s.cloth.collision.searchRadius = c.get<float>("synth.gt_cloth.search_radius_m");
  positive(s.cloth.collision.searchRadius, "synth.gt_cloth.search_radius_m");
  s.cloth.dressing = DressingParams::fromConfig(c);
  s.cloth.dressing.settleFrames = c.get<int>("synth.gt_cloth.settle_frames");
  if (s.cloth.dressing.settleFrames < 0) {
    throw UsageError("config: synth.gt_cloth.settle_frames must be >= 0");
  }
  s.sensor = SensorParams::fromConfig(c);
  s.checkpointEvery = c.get<int>("synth.checkpoint_every");
  if (s.checkpointEvery < 1) throw UsageError("config: synth.checkpoint_every must be >= 1");
  s.outerThicknessM = c.get<double>("synth.outer_thickness_m");
  s.outerVoxelM = c.get<double>("synth.outer_voxel_m");
  if (!(s.outerThicknessM > 0) || !(s.outerVoxelM > 0)) {
    throw UsageError("config: synth.outer_thickness_m and synth.outer_voxel_m must be > 0");
  }
  return s;
}

SynthGenerator::SynthGenerator(const SynthSpec& spec, const BodyModel& pipelineBody,
                               std::uint32_t seed)
    : spec_(spec), seed_(seed) {
  // Ground-truth body: a random shape of the pipeline's model, then moved off the model.
  std::mt19937 rng(seed);
  beta_ = Eigen::VectorXd::Zero(pipelineBody.shapeCount());
  for (int k = 0; k < beta_.size(); ++k) {
    const double u = static_cast<double>(rng()) / 4294967296.0;  // [0, 1), portable
    beta_[k] = (2.0 * u - 1.0) * spec.shapeRangeSd;
  }
  logInfo("synth: ground-truth body (shape drawn, perturbed off the model)");
  gtBody_ = perturbBody(pipelineBody, beta_, spec.perturbation, seed, &perturbation_);
  restJoints_ = bodyRestJoints(gtBody_);

  // Motion: turn-around, then the performance.
  TurnaroundOptions turn;
  turn.durationSeconds = spec.turnaroundS;
  turn.fps = spec.fps;
  turn.aPoseDegrees = spec.aPoseDeg;
  turn.legAbductionDegrees = spec.legAbductionDeg;
  turn.restJoints = restJoints_;
  const PoseSequence turnaround = turnaroundMotion(turn);
  const int performanceFrames = static_cast<int>(std::lround(spec.performanceS * spec.fps));
  PoseSequence performance;
  if (spec.motion == "procedural") {
    PerformanceOptions p;
    p.durationSeconds = spec.performanceS;
    p.fps = spec.fps;
    p.seed = seed;
    p.aPoseDegrees = spec.aPoseDeg;
    p.restJoints = restJoints_;
    performance = proceduralPerformance(p);
  } else {
    const std::filesystem::path clip = spec.motion;
    if (!std::filesystem::is_regular_file(clip)) {
      throw InputError(clip.string(), "motion clip is missing or not a file");
    }
    RetargetOptions options;
    options.targetFps = spec.fps;
    options.restFloorY = 0.0;
    PoseSequence full = importBvh(clip, restJoints_, options);  // InputError on a bad file
    const int first = static_cast<int>(std::lround(spec.clipStartS * spec.fps));
    const int available = static_cast<int>(full.frames.size()) - first;
    if (available < performanceFrames) {
      throw InputError(clip.string(),
                       "clip too short: " + std::to_string(std::max(available, 0)) +
                           " frames at " + std::to_string(spec.fps) + " fps from " +
                           std::to_string(spec.clipStartS) + " s, the performance needs " +
                           std::to_string(performanceFrames) + " (synth.performance_s)");
    }
    full.frames.erase(full.frames.begin(), full.frames.begin() + first);
    full.frames.resize(performanceFrames);
    performance = alignClipStart(full);
  }
  if (static_cast<int>(performance.frames.size()) > performanceFrames) {
    performance.frames.resize(performanceFrames);
  }
  const int blend = static_cast<int>(std::lround(spec.blendS * spec.fps));
  poses_ = blendSequences(turnaround, performance, blend, &restJoints_);
  poses_.source = spec.motion;
  poses_.restJoints = restJoints_;  // gt/body/poses.json belongs to gt/body/model.body
  turnaroundFrames_ = static_cast<int>(turnaround.frames.size());

  // Cameras. The world is the body frame (y up, floor y = 0, subject at the origin).
  main_ = mainCameraPose(spec.cameraDistanceM, spec.cameraHeightM, spec.targetHeightM);
  back_ = backCameraPose(spec.cameraDistanceM, spec.cameraHeightM, spec.targetHeightM);
  SynthEnvironment env;
  env.rearWallDistanceM = spec.cameraDistanceM + 1.0f;
  env.wallDistanceM = spec.cameraDistanceM;
  environment_ = makeEnvironment(env);
  // Rendering happens in main-camera coordinates: the environment moves there once.
  for (TriMesh* m : {&environment_.floor, &environment_.wall, &environment_.rearWall}) {
    *m = transformMesh(*m, main_.worldToCamera);
  }
  // The main camera must see the subject in every frame: all 24 joints in front of it and
  // inside the image (with a margin for the limbs around them).
  const double margin = 4.0;
  for (int i = 0; i < frameCount(); ++i) {
    const JointPositions j = joints(i);
    for (int k = 0; k < kJointCount; ++k) {
      const Eigen::Vector3d& p = j[k];
      const double u = spec.camera.fx * p.x() / p.z() + spec.camera.cx;
      const double v = spec.camera.fy * p.y() / p.z() + spec.camera.cy;
      if (!(p.z() > 0.5) || u < margin || v < margin || u > spec.camera.width - 1 - margin ||
          v > spec.camera.height - 1 - margin) {
        throw InputError(spec.motion == "procedural" ? std::string("synth.camera") : spec.motion,
                         "the main camera does not see the subject in frame " +
                             std::to_string(i) + ": joint " + kJointNames[k] + " projects to (" +
                             std::to_string(u) + ", " + std::to_string(v) + ") at depth " +
                             std::to_string(p.z()) + " m (move the camera back or shorten "
                             "the motion)");
      }
    }
  }
  logInfo("synth: ground-truth garments (" + std::string(garmentTypeName(spec.cloth.upper)) +
          ", " + garmentTypeName(spec.cloth.lower) + ", " + std::to_string(spec.cloth.edgeM) +
          " m edges)");
  cloth_ = std::make_unique<GroundTruthCloth>(gtBody_, spec.cloth);
}

SynthGenerator::~SynthGenerator() = default;

Eigen::Matrix4d SynthGenerator::mainFromBack() const {
  return mainFromCamera(main_, back_).cast<double>();
}

JointPositions SynthGenerator::joints(int i) const {
  const JointPositions world = posedJoints(restJoints_, poses_.frames.at(i));
  const Eigen::Matrix4d T = main_.worldToCamera.cast<double>();
  JointPositions out;
  for (int k = 0; k < kJointCount; ++k) {
    out[k] = T.topLeftCorner<3, 3>() * world[k] + T.topRightCorner<3, 1>();
  }
  return out;
}

int SynthGenerator::clothVertexCount() const { return cloth_->vertexCount(); }

int SynthGenerator::pushedLastFrame() const { return cloth_->pushedLastFrame(); }

void SynthGenerator::start() {
  cloth_->start(poses_.frames.at(0));
  current_ = 0;
}

void SynthGenerator::advance() {
  if (current_ < 0) throw std::logic_error("SynthGenerator::advance before start");
  if (current_ + 1 >= frameCount()) throw std::logic_error("SynthGenerator: past the last frame");
  ++current_;
  cloth_->advance(poses_.frames[current_]);
}

std::vector<float> SynthGenerator::saveState() const { return cloth_->saveState(); }

void SynthGenerator::restoreState(int frame, const std::vector<float>& state) {
  cloth_->restoreState(state, poses_.frames.at(frame));
  current_ = frame;
}

SynthScene SynthGenerator::scene() const {
  SynthScene s;
  s.body = transformMesh(cloth_->body(), main_.worldToCamera);
  s.body.colors.clear();
  s.upper = transformMesh(cloth_->upper(), main_.worldToCamera);
  s.lower = transformMesh(cloth_->lower(), main_.worldToCamera);
  s.joints = joints(current_);
  return s;
}

SynthImages SynthGenerator::render(const SynthScene& scene) const {
  // Everything is rendered in main-camera coordinates (the environment was moved there
  // once): the main camera at the identity, the back camera from main coordinates.
  const Eigen::Matrix4f worldToMain = main_.worldToCamera;
  const std::vector<Vec3f>& upperRest = cloth_->upperRest().vertices;
  const std::vector<Vec3f>& lowerRest = cloth_->lowerRest().vertices;
  std::vector<SynthSurface> surfaces = environment_.surfaces();
  SynthSurface body;
  body.mesh = &scene.body;
  body.label = 3;
  body.albedo = spec_.skinAlbedo;
  body.backFaceCulling = true;
  SynthSurface upper;
  upper.mesh = &scene.upper;
  upper.label = 1;
  upper.albedo = spec_.upperAlbedo;
  upper.patternContrast = spec_.patternContrast;
  upper.patternPeriodM = spec_.patternPeriodM;
  upper.patternPoints = &upperRest;  // the print moves with the cloth
  SynthSurface lower = upper;
  lower.mesh = &scene.lower;
  lower.label = 2;
  lower.albedo = spec_.lowerAlbedo;
  lower.patternContrast = 0.0f;  // plain trousers; the shirt is printed
  lower.patternPoints = &lowerRest;
  surfaces.push_back(body);
  surfaces.push_back(upper);
  surfaces.push_back(lower);
  SynthLighting light;
  light.towardLight = worldToMain.topLeftCorner<3, 3>() * light.towardLight;

  SynthImages out;
  out.main = renderSynthView(spec_.camera, Eigen::Matrix4f::Identity(), surfaces, light);
  out.back = renderSynthView(spec_.camera, back_.worldToCamera * main_.cameraToWorld(), surfaces,
                             light);
  // Independent noise per camera: the back camera draws from another seed stream.
  const std::uint64_t seed = seed_;
  out.mainSensor = makeSensorFrame(out.main, spec_.camera, spec_.sensor, seed, current_);
  out.backSensor = makeSensorFrame(out.back, spec_.camera, spec_.sensor,
                                   seed ^ 0x9e3779b97f4a7c15ull, current_);
  return out;
}

}  // namespace simulcap
