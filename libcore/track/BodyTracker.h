#pragma once
/// @file BodyTracker.h
/// @brief The articulated body tracker's per-frame kernel (paper Sec. 4.1, Eq. 1): ICP
/// iterations of projective correspondences and one Gauss-Newton step each on the energy
/// l_data E_data + l_behind E_behind + l_pri E_pri (TrackingTerms.h) over the 75 pose
/// increments. Stages (fuse, track-body) and the real-time loop call track() per frame.
///
/// Per ICP iteration: skin the body at the pose (levers), render it from the main camera
/// (z-buffer, back faces culled) for visibility, search data and behind pairs, fix the
/// prior's mixture component at the pose, assemble the normal equations (Huber weights on
/// the data rows), solve with Levenberg damping (hands frozen: outside the prior) and
/// apply the step (PoseLinearization::apply). After the last iteration the terms are
/// evaluated once more at the result, so the reported energies are the final pose's.

#include <Eigen/Core>
#include <memory>

#include "body/BodyModel.h"
#include "body/PosePrior.h"
#include "body/Skinning.h"
#include "render/Rasterizer.h"
#include "track/DepthObservation.h"
#include "track/TrackParams.h"
#include "track/TrackingTerms.h"

namespace simulcap {

/// @brief Each term's value at a pose (unweighted sums: m^2 for data and behind, the
/// prior's units for the prior) and the pair counts that made them.
struct BodyTrackEnergies {
  double data = 0, behind = 0, prior = 0;
  int dataPairs = 0, behindPairs = 0;
  int visibleVertices = 0;
  /// Share of the sampled person depth pixels (every depthToModelStep-th) that a body
  /// vertex explains: a depth-to-model pair within explainedM (point and plane); 1 when
  /// depth-to-model pairs are off. A track off the person leaves depth unexplained.
  double explainedShare = 1.0;
};

struct BodyTrackResult {
  BodyPose pose;
  BodyTrackEnergies energies;  ///< at the result
  int iterations = 0;
};

class BodyTracker {
 public:
  /// @brief @p model at shape @p shape (empty = 0); @p prior may be null (no prior term)
  /// and must outlive the tracker.
  BodyTracker(const BodyModel& model, const Eigen::VectorXd& shape, const PosePrior* prior,
              const BodyTrackParams& params, const PinholeCamera& camera);

  /// @brief Tracks one frame from @p start (icpIterations iterations, every joint).
  BodyTrackResult track(const DepthObservation& obs, const BodyPose& start);
  /// @brief Fits from a start far off (initialisation, recovery after a loss), coarse to
  /// fine: icpIterations with the root alone under the wider gate coarseMaxDistanceM, then
  /// with the torso (pelvis, hips, spine), then @p rounds times track(). A limb started 20 degrees off overlaps the torso in the
  /// image and pulls it into a twist unless the torso is placed first (measured: 3 of 9
  /// perturbed starts stuck at 20-40 mm without the first two stages, none of those with).
  BodyTrackResult fit(const DepthObservation& obs, const BodyPose& start, int rounds = 2);
  /// @brief The first-frame initialisation with shape (paper Sec. 3, issue 13 item 2) for a
  /// person standing on the floor (world y = 0, y up): the smallest shape change that
  /// gives the body the stature of the observation's top above the floor, fit() from
  /// @p start, then up to shapeIterations Levenberg-Marquardt iterations on the pose and the
  /// shape coefficients together (85 unknowns). Each iteration searches the pairs at the
  /// current estimate, builds the Gauss-Newton system of the data and behind terms plus
  /// lambda_shape |beta|^2 (beta in population sd; no pose prior: see the .cpp), and
  /// accepts a step (shape part at most shapeStepSd) only if it lowers that energy on those
  /// pairs, growing the damping until it does; none does: converged. The shape stays the
  /// tracker's (shape()). A body without shape blend shapes (a personalised body) gets
  /// fit() alone.
  BodyTrackResult fitWithShape(const DepthObservation& obs, const BodyPose& start);
  /// @brief The first frame of a capture: the A-pose (arms 45 degrees down) standing on
  /// the floor at the world origin (under the person), facing the camera, fitted by
  /// fitWithShape() for a body with shape blend shapes, else by fit() with @p rounds.
  BodyTrackResult initialise(const DepthObservation& obs, int rounds);
  /// @brief The shape coefficients the tracker skins with (empty or zero = the template).
  const Eigen::VectorXd& shape() const { return shape_; }
  /// @brief Sets them (a resumed run restores the first frame's fit).
  void setShape(const Eigen::VectorXd& shape) { shape_ = shape; }
  /// @brief True if the body has shape blend shapes to estimate.
  bool hasShapeSpace() const { return hasShapeSpace_; }
  /// @brief The terms at @p pose (skins, renders, searches; no step).
  BodyTrackEnergies evaluate(const DepthObservation& obs, const BodyPose& pose);

  const BodyTrackParams& params() const { return params_; }
  void setParams(const BodyTrackParams& params) { params_ = params; }
  const SkinningModel& skinning() const { return skin_; }
  /// @brief The last skinning (vertices and levers at the last pose linearised).
  const SkinningWorkspace& workspace() const { return ws_; }
  /// @brief The world-frame vertex normals of the last skinning.
  const std::vector<double>& vertexNormals() const { return normals_; }
  /// @brief The data pairs of the last skinning (model-to-depth, then depth-to-model).
  const std::vector<DataPair>& dataPairs() const { return data_; }

 private:
  /// @brief Skins @p pose with levers, renders, searches the pairs into members.
  void linearise(const DepthObservation& obs, const BodyPose& pose,
                 unsigned outputs = kSkinPoseJacobian);
  /// @brief The energy of the current pairs (data, behind) with the points of @p skinned
  /// plus lambda_shape |@p shape|^2 (fitWithShape's objective).
  double energyOnPairs(const SkinningResults& skinned, const Eigen::VectorXd& shape) const;
  /// @brief fitWithShape's first step: shape_ moved by the smallest change (least norm in
  /// sd) that makes the rest stature the height of the observation's top above the floor.
  void initialiseStature(const DepthObservation& obs);
  BodyTrackEnergies energiesOfPairs(const DepthObservation& obs) const;
  /// @brief n_u . (v - u) at the last skinning.
  double dataResidual(const DataPair& p) const;
  /// @brief icpIterations steps with the increments of @p frozen held at 0.
  BodyPose iterate(const DepthObservation& obs, BodyPose pose, const std::vector<int>& frozen);
  /// @brief @p frozen plus every joint whose subtree's vertices (by dominant skinning
  /// weight) hold fewer than minObservedPairs of the current data pairs: a limb the depth
  /// does not see keeps its angles instead of drifting to the prior's mode.
  std::vector<int> withUnobserved(std::vector<int> frozen) const;

  BodyTrackParams params_;
  const PosePrior* prior_;
  Eigen::VectorXd shape_;
  SkinningModel skin_;
  SkinningWorkspace ws_;
  ChainGroups chainGroups_;  ///< the normal equations' dense blocks (one-time setup)
  TriMesh cameraMesh_;
  Rasterizer raster_;
  std::vector<double> normals_;
  std::vector<int> dominantJoint_;  ///< per vertex: the joint of its largest skinning weight
  bool hasShapeSpace_ = false;
  std::vector<DataPair> data_;
  std::size_t depthToModelBegin_ = 0;  ///< data_[depthToModelBegin_..] are depth-to-model
  std::vector<BehindPair> behind_;
  BodyPose pose_;
  int visible_ = 0;
};

}  // namespace simulcap
