#pragma once
/// @file FuseStage.h
/// @brief The run of stage `fuse` once its inputs are read: each turn-around frame's depth
/// restricted to the person, fused by TurnaroundFusion, checkpointed; then the artifact
/// (tsdf.vdb, parsing.vdb, surface.ply, report.json, previews). simulcap-fuse (the poses
/// given or tracked) and simulcap-oracle fuse (the true poses) differ only in their inputs.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "body/BodyModel.h"
#include "body/Skeleton.h"
#include "scene/WorldFrame.h"

namespace simulcap {

class RgbdSequence;
class StageContext;

struct FuseStageInputs {
  std::filesystem::path parseDir;  ///< the parse artifact (labels/%06d.png)
  WorldFrame world;                ///< the world frame of the poses (floor.json)
  BodyModel model;                 ///< the body the poses move
  std::vector<BodyPose> turnPoses; ///< one per turn-around frame, world frame
  /// @brief The provenance written to stage.json besides the sequence and parse.
  std::vector<std::pair<std::string, std::filesystem::path>> provenance;
};

/// @brief The total turn (radians) of the root about the vertical over @p poses.
double totalTurn(const std::vector<BodyPose>& poses);

/// @brief Checks what a fuse run needs before anything is written: the turn-around's poses
/// turn at least a quarter turn (InputError naming @p posesFile) and every turn-around
/// frame has its parse labels (InputError naming the missing file).
void checkFuseInputs(const RgbdSequence& seq, const FuseStageInputs& in, const std::filesystem::path& posesFile);

/// @brief Fuses the turn-around of @p seq into ctx's output folder (config sections
/// `depth`, `person`, `fuse`), resuming from its checkpoint when there is one.
void runFuseStage(StageContext& ctx, const RgbdSequence& seq, const std::filesystem::path& seqDir,
                  const FuseStageInputs& in);

}  // namespace simulcap
