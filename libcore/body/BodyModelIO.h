#pragma once
/// @file BodyModelIO.h
/// @brief Validation of a BodyModel, the `.body` file format and pose-sequence files.
///
/// `.body` (version 1, documented in libcore/body/README.md): an 8-byte magic
/// "SCBODY\n\0", a little-endian uint64 header length, a UTF-8 JSON header (format,
/// version, counts, names, and for every array block its dtype, shape and byte range),
/// then raw little-endian blocks (float32 / int32 / uint8), each 16-byte aligned.
/// Pose sequences are JSON: {"format", "version", "fps", "source", "joint_names" [24],
/// "frames": [[72 axis-angle numbers, 3 translation numbers], ...]}.

#include <filesystem>
#include <string>

#include "body/BodyModel.h"
#include "body/Kinematics.h"

namespace simulcap {

/// @brief Tolerance on the sums of skin weights and joint-regressor weights (each must be
/// 1 within it).
inline constexpr double kBodyWeightSumTolerance = 1e-4;

/// @brief Empty string if @p model is consistent, else the first problem with its place,
/// e.g. "vertex 812: skin weights sum to 0.93" or "joint regressor row left_knee refers to
/// vertex 20000 of 12000". Checks: at least one vertex; sizes of shape directions, shape
/// names, skin arrays and part labels; finite numbers; face indices in range and distinct;
/// regressor rows non-empty, vertices in range, finite weights summing to 1; skin weights
/// finite, >= 0, summing to 1, joint indices in [0, 24); part labels < BodyPart::kCount.
std::string validateBodyModel(const BodyModel& model);

/// @brief Reads a `.body` file and validates it; throws InputError naming @p path and the
/// place of the first problem (header field, block, vertex, joint).
BodyModel readBodyModel(const std::filesystem::path& path);

/// @brief Atomically writes @p model as a `.body` file (version 1). Throws
/// std::invalid_argument if validateBodyModel(@p model) fails; nothing is written then.
void writeBodyModel(const std::filesystem::path& path, const BodyModel& model);

/// @brief Reads a pose-sequence JSON file; throws InputError naming @p path and the frame
/// or field (wrong frame length, non-finite number, joint names not SMPL's, fps <= 0).
PoseSequence readPoseSequence(const std::filesystem::path& path);

/// @brief Atomically writes @p sequence as pose-sequence JSON (one frame per line, doubles
/// with round-trip precision).
void writePoseSequence(const std::filesystem::path& path, const PoseSequence& sequence);

/// @brief Throws InputError naming @p posesFile when its poses were made for another body:
/// a rest joint of the file differs from @p bodyRestJoints (the body of @p bodyFile at the
/// shape in use, bodyRestJoints()) by more than @p toleranceM. A file without rest joints
/// (older files) cannot be checked and passes.
void requirePosesMatchBody(const PoseSequence& poses, const JointPositions& bodyRestJoints,
                           const std::filesystem::path& posesFile,
                           const std::filesystem::path& bodyFile, double toleranceM = 1e-3);

/// @brief The rest (T-pose) joints J(beta) of @p model; an empty @p beta means 0.
JointPositions bodyRestJoints(const BodyModel& model, const Eigen::VectorXd& beta = {});

/// @brief @p model with the shape @p beta baked into its template (T + S beta) and its shape
/// blend shapes zeroed (same size): a personalised body, used at beta = 0. An empty or zero
/// @p beta returns @p model unchanged.
BodyModel bodyAtShape(const BodyModel& model, const Eigen::VectorXd& beta);

}  // namespace simulcap
