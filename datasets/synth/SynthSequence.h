#pragma once
/// @file SynthSequence.h
/// @brief The synthetic RGBD sequence generator (issue 5): a clothed person who first
/// turns around once in A-pose, then performs, seen by a Kinect-like main camera and a
/// reference camera behind them, with ground truth for everything.
///
/// One SynthGenerator holds what is fixed for a sequence (the ground-truth body, the
/// motion, the cameras, the environment) and the ground-truth cloth simulation, which runs
/// frame by frame in order. Per frame it gives the scene in main-camera coordinates
/// (body, upper and lower garment, 24 joints) and renders both cameras: clean depth,
/// labels and shaded colour, then the sensor's noisy depth and colour
/// (libcore/camera/SensorModel.h). The stage simulcap-synth writes what it gives in the
/// layout of datasets/README.md.
///
/// Frames: [0, turnaround) the turn-around (TurnaroundOptions), then the performance
/// (procedural, or a retargeted BVH clip aligned to start where the turn ended), the two
/// joined by a blend (blendSequences). The turn-around's first frame is the canonical
/// frame (gt/canonical/).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "body/BodyModel.h"
#include "body/BodyPerturbation.h"
#include "body/Kinematics.h"
#include "body/SynthMotion.h"
#include "camera/PinholeCamera.h"
#include "camera/SensorModel.h"
#include "synth/GroundTruthCloth.h"
#include "synth/SynthRender.h"

namespace simulcap {

class Config;

/// @brief Everything the generator needs to know (config section "synth", see
/// configs/default.jsonc for the meaning and source of each value).
struct SynthSpec {
  double fps = 30.0;
  double turnaroundS = 5.0;
  double aPoseDeg = 45.0;
  double legAbductionDeg = 14.0;  ///< hips spread during the turn-around
  double performanceS = 10.0;
  double blendS = 0.5;
  std::string motion = "procedural";  ///< or the path of a BVH clip
  double clipStartS = 0.0;
  Vec3f upperAlbedo{0.60f, 0.08f, 0.06f}, lowerAlbedo{0.06f, 0.12f, 0.45f},
      skinAlbedo{0.70f, 0.47f, 0.36f};
  float patternContrast = 0.25f, patternPeriodM = 0.06f;
  double shapeRangeSd = 1.0;
  BodyPerturbationOptions perturbation;
  PinholeCamera camera{640, 480, 525.0, 525.0, 319.5, 239.5};
  float cameraDistanceM = 2.5f, cameraHeightM = 1.0f, targetHeightM = 0.9f;
  GroundTruthClothOptions cloth;
  SensorParams sensor;
  int checkpointEvery = 10;
  double outerThicknessM = 0.004, outerVoxelM = 0.002;  ///< gt/canonical/outer.ply

  /// @brief Reads "synth" (and "sensor", and "cloth" for the constants the ground truth
  /// shares with the capture: mass, damping, gravity, collision, dressing). Unknown garment
  /// names or out-of-range values throw UsageError naming the key.
  static SynthSpec fromConfig(const Config& config);
};

/// @brief The scene of one frame, main-camera coordinates (OpenCV: y down, z forward).
struct SynthScene {
  TriMesh body, upper, lower;
  JointPositions joints;
};

/// @brief Both cameras' pictures of one frame.
struct SynthImages {
  SynthView main, back;        ///< clean renders (depth, labels, normals, colour)
  SynthFrame mainSensor, backSensor;  ///< what the sensor records
};

class SynthGenerator {
 public:
  /// @brief Prepares the sequence: ground-truth body from @p pipelineBody (random shape
  /// from @p seed, then perturbed off the model), the motion (a BVH clip when spec.motion
  /// is a path: InputError naming it if unreadable or shorter than asked), the cameras
  /// (InputError if the main camera does not see the subject in some frame) and the
  /// ground-truth garments. Progress goes to the log.
  SynthGenerator(const SynthSpec& spec, const BodyModel& pipelineBody, std::uint32_t seed);
  ~SynthGenerator();

  const SynthSpec& spec() const { return spec_; }
  int frameCount() const { return static_cast<int>(poses_.frames.size()); }
  int turnaroundFrames() const { return turnaroundFrames_; }
  /// @brief The ground-truth body (its rest shape is the perturbed one; beta = 0).
  const BodyModel& groundTruthBody() const { return gtBody_; }
  /// @brief The shape drawn for the pipeline's model before the perturbation.
  const Eigen::VectorXd& drawnShape() const { return beta_; }
  const BodyPerturbationInfo& perturbationInfo() const { return perturbation_; }
  /// @brief Per-frame poses of the ground-truth body (body frame, y up).
  const PoseSequence& poses() const { return poses_; }
  /// @brief World (body frame) to main camera, and the reference camera's pose.
  const SynthCameraPose& mainCamera() const { return main_; }
  const SynthCameraPose& backCamera() const { return back_; }
  /// @brief T_main_from_cam of the back camera.
  Eigen::Matrix4d mainFromBack() const;
  /// @brief Joints of frame @p i in main-camera coordinates.
  JointPositions joints(int i) const;
  /// @brief Ground-truth cloth vertex count.
  int clothVertexCount() const;

  // --- Simulation, in frame order ---------------------------------------------------
  /// @brief Dresses and settles the cloth on frame 0; afterwards the state is frame 0's.
  void start();
  /// @brief Simulates the next frame (current + 1).
  void advance();
  /// @brief Cloth vertices the ground-truth fail-safe put back out of the body in the
  /// last advance (GroundTruthCloth::advance).
  int pushedLastFrame() const;
  /// @brief The frame the cloth state belongs to (-1 before start).
  int currentFrame() const { return current_; }
  /// @brief Checkpoint of the cloth state of currentFrame().
  std::vector<float> saveState() const;
  /// @brief Continues from a checkpoint of frame @p frame.
  void restoreState(int frame, const std::vector<float>& state);

  /// @brief The scene of currentFrame() in main-camera coordinates.
  SynthScene scene() const;
  /// @brief Renders both cameras for currentFrame() (noise drawn from seed and frame).
  SynthImages render(const SynthScene& scene) const;

 private:
  SynthSpec spec_;
  std::uint32_t seed_;
  Eigen::VectorXd beta_;
  BodyPerturbationInfo perturbation_;
  BodyModel gtBody_;
  JointPositions restJoints_;
  PoseSequence poses_;
  int turnaroundFrames_ = 0;
  SynthCameraPose main_, back_;
  SynthEnvironmentMeshes environment_;  ///< in main-camera coordinates
  std::unique_ptr<GroundTruthCloth> cloth_;
  int current_ = -1;
};

}  // namespace simulcap
