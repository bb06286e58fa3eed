#pragma once
/// @file InnerBody.h
/// @brief The undressed body inside the fused dressed surface (paper Sec. 3, the inner layer
/// of DoubleFusion's double layer): the shape coefficients beta and the canonical pose of a
/// body model with shape blend shapes, fitted to the canonical volumes by damped
/// Gauss-Newton (dense normal equations: 75 pose and S shape unknowns).
///
/// D(x) is the signed distance to the fused level set with a wide interior band (the
/// magnitude OpenVDB's unsigned distance to the level set's mesh, the sign the flood-filled
/// TSDF's; negative inside), n(x) its gradient. Each posed body vertex v_i with an observed
/// fused surface point p_i = v_i - D n within maxDataDistanceM takes p_i's most frequent
/// label and gives one residual (after DoubleFusion's shape term):
///   skin:  r = sqrt(lambdaSkin) D(v_i)                         (the body is the surface)
///   cloth: r = sqrt(lambdaOutside) (D(v_i) + c)  if D(v_i) + c > 0  (closer than the
///          clearance c, or outside: pushed in)
///          r = sqrt(lambdaPull) (D(v_i) + c)     otherwise           (pulled out, weakly)
/// and every other vertex outside (D > 0, cloth or without data) r = sqrt(lambdaOutside)
/// D(v_i). Priors: lambdaShape |beta|^2 (beta in standard deviations), lambdaPose |delta|^2
/// per step on the joints' world-axis increments and the root translation (the pose stays
/// near the given one). The first poseOnlyIterations steps hold the shape: the given pose
/// is usually another skeleton's, and shape steps taken before the limbs align go astray.
/// A step is kept only if it lowers the energy at the labels of its iteration; otherwise
/// the damping grows.
///
/// Status (issue 16): recovers a known shape of a bare body from its own level set (the
/// test); on fused volumes of the synthetic sequences it does not yet approach the
/// shape-space floor (libcore/volume/README.md), so the stage does not run it yet.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <openvdb/openvdb.h>

#include "body/BodyModel.h"
#include "body/Skeleton.h"
#include "mesh/TriMesh.h"

namespace simulcap {

class Config;

struct InnerBodyParams {
  double clearanceM = 0.004;      ///< c: the body stays this far behind cloth-labelled surface
  double maxDataDistanceM = 0.04; ///< vertices farther from the surface give no data residual
  double lambdaSkin = 1.0;
  double lambdaPull = 0.1;
  double lambdaOutside = 10.0;
  double lambdaShape = 1e-4;      ///< per sd^2
  double lambdaPose = 1e-3;       ///< per rad^2 (and m^2 of the root) of each step
  int iterations = 40;
  double interiorBandM = 0.12;    ///< the signed distance's band inside the surface
  double outsideToleranceM = 0.0025;  ///< a vertex counts as outside beyond this (half a voxel:
                                  ///< bare skin fitted to the fused skin straddles it)
  bool fitPose = true;            ///< false: the shape and the root translation only
  int poseOnlyIterations = 10;    ///< first steps with the shape held (the given pose is for
                                  ///< another skeleton: the limbs align first)

  static InnerBodyParams fromConfig(const Config& config);
  /// @brief "" or the first problem (a key and why).
  std::string validate() const;
};

struct InnerBodyResult {
  Eigen::VectorXd beta;  ///< shape coefficients (standard deviations)
  BodyPose pose;         ///< the canonical pose (world frame) for the shape model at beta
  TriMesh posed;         ///< the body at beta and pose, canonical main-camera coordinates
  std::vector<float> signedDistance;  ///< D per posed vertex (negative inside)
  int skinVertices = 0, clothVertices = 0, withoutData = 0;  ///< at the last iteration
  double outsideShare = 0;   ///< share of vertices with D > outsideToleranceM
  double energyStart = 0, energyEnd = 0;
  int iterations = 0;        ///< accepted steps
};

/// @brief Fits @p model (with shape blend shapes) started at @p startPose (world frame)
/// and @p startBeta (empty: the mean shape) to the canonical volumes: @p tsdf the flood-filled level set (tsdf.vdb's
/// "tsdf"), @p weight (its "weight"; 0 = unobserved) and @p labels (parsing.vdb's
/// upper, lower, skin frequencies), all in canonical main-camera coordinates =
/// @p worldToMain applied to the world frame. std::invalid_argument for a model without
/// shape blend shapes or invalid params.
InnerBodyResult fitInnerBody(const BodyModel& model, const BodyPose& startPose, const Eigen::Matrix4d& worldToMain,
                             const openvdb::FloatGrid& tsdf, const openvdb::FloatGrid& weight,
                             const std::array<openvdb::FloatGrid::Ptr, 3>& labels, const InnerBodyParams& params,
                             const Eigen::VectorXd& startBeta = {});

/// @brief D of @p points against @p tsdf rebuilt as above (negative inside).
std::vector<float> signedDistancesTo(const openvdb::FloatGrid& tsdf, const std::vector<Vec3f>& points,
                                     double interiorBandM);

}  // namespace simulcap
