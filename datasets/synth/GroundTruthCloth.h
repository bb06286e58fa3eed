#pragma once
/// @file GroundTruthCloth.h
/// @brief The synthetic sequences' ground-truth garments: an upper and a lower garment
/// made on the ground-truth body (GarmentDressing.h), skinned to the first pose, settled,
/// then simulated frame by frame on the moving body with body collision. The settings are
/// the generator's own (config "synth.gt_cloth"), NOT the capture's: a finer mesh, the
/// second integrator and a material that is not the capture's default (docs/design.md, "Data":
/// the evaluation must not flatter itself).
///
/// The cloth state after any frame can be saved and restored, so an interrupted generator
/// resumes to byte-identical output: a frame depends only on the cloth state after the
/// previous frame and on the body of the two frames (BodyCollider searches afresh in
/// every frame).

#include <memory>
#include <vector>

#include "body/BodyModel.h"
#include "body/Skeleton.h"
#include "body/Skinning.h"
#include "cloth/BodyCollision.h"
#include "cloth/ClothParams.h"
#include "cloth/ClothSolver.h"
#include "garment/Garment.h"
#include "garment/GarmentDressing.h"
#include "mesh/TriMesh.h"

namespace simulcap {

struct GroundTruthClothOptions {
  GarmentType upper = GarmentType::kTShirt;
  GarmentType lower = GarmentType::kTrousers;
  double edgeM = 0.01;           ///< remeshing target of the ground-truth garments
  ClothParams params;            ///< material, integrator, steps (mass: areal density)
  BodyCollisionParams collision;
  DressingParams dressing;
  /// The lower garment's waistband follows the body (its boundary loop at the waist is
  /// pinned to the skinned garment, as an elastic waistband holds real trousers up):
  /// without it the paper's heavy cloth (1 g per 2 cm vertex) slides down over the hips.
  bool waistband = true;
};

class GroundTruthCloth {
 public:
  /// @brief Builds both garments on @p body at its rest shape (beta = 0: a perturbed
  /// ground-truth body has no shape space) and binds them to its skinning.
  GroundTruthCloth(const BodyModel& body, const GroundTruthClothOptions& options);

  /// @brief Skins the garments to @p first, pushes them out of the body and settles them
  /// (options.dressing.settleFrames frames on the still body).
  void start(const BodyPose& first);
  /// @brief Simulates one frame: the body moves from the previous pose to @p pose. Then a
  /// fail-safe for the ground truth: every cloth vertex inside the body (an exact inside
  /// test) is put back on its surface at the collision thickness and stopped. The
  /// simulator's per-step collision works on one cached triangle per vertex, so a vertex
  /// squeezed between two body parts (armpit, crotch) can end a frame inside the other
  /// one; the ground truth must never show that. pushedLastFrame() counts them.
  void advance(const BodyPose& pose);
  int pushedLastFrame() const { return pushed_; }

  /// @brief The posed body of the last start/advance (body frame, with normals).
  const TriMesh& body() const { return bodyMesh_; }
  /// @brief The garments now (body frame, with normals).
  TriMesh upper() const;
  TriMesh lower() const;
  /// @brief Rest meshes (topology and rest shape of the ground truth).
  const TriMesh& upperRest() const { return upperRest_; }
  const TriMesh& lowerRest() const { return lowerRest_; }
  int vertexCount() const { return solver_->vertexCount(); }

  /// @brief Positions and velocities (x then v, 4 floats each) for a checkpoint.
  std::vector<float> saveState() const;
  /// @brief Restores a saveState() taken after the frame whose pose was @p pose.
  void restoreState(const std::vector<float>& state, const BodyPose& pose);

 private:
  void poseBody(const BodyPose& pose);

  const BodyModel& model_;
  GroundTruthClothOptions options_;
  SkinningModel skin_;
  SkinningWorkspace ws_;
  TriMesh upperRest_, lowerRest_;
  GarmentBinding binding_;  ///< both garments, upper first
  std::unique_ptr<ClothSolver> solver_;
  std::unique_ptr<BodyCollider> collider_;
  TriMesh bodyMesh_;
  std::vector<int> waistband_;  ///< model vertices of the lower garment's waist loop
  int pushed_ = 0;
};

}  // namespace simulcap
