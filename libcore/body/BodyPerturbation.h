#pragma once
/// @file BodyPerturbation.h
/// @brief The ground-truth body of the synthetic sequences is NOT a member of the body
/// model the pipeline fits (otherwise the tracker would see its own exact body): the
/// model's rest template at a shape beta is changed by
///
///   (b) proportions off the shape basis: per-segment affine maps blended by the skin
///       weights (linear blend of the rest-space maps, as LBS blends bone transforms):
///       each limb bone k -> child is stretched along its rest direction u_k by
///       (1 + e_k) about joint k, with upper arm / forearm and thigh / shin changed in
///       opposite directions so the limb's total length (and so hands and feet, and the
///       soles on the floor) stays put, left and right drawn independently (the shape
///       basis is left-right symmetric), and the torso (pelvis, spine1-3) scaled in width
///       (x) and depth (z) in opposite directions about its vertical axis;
///       joint k's map is A_k(p) = A_parent(J_k) + L_k (p - J_k), so the children follow;
///   (a) a smooth zero-mean displacement d_i along the (smoothed) vertex normals: white noise over
///       the surface (area-normalised) diffused by the cotangent-Laplacian heat equation
///       (several implicit steps, correlation length ~ noiseLengthScale), scaled so that
///       its area-weighted RMS is surfaceRms, soft-limited by an envelope
///       d = E tanh(s f / E) with E <= surfaceMax, reduced to clearanceFraction of the
///       local gap (to surfaces in front, e.g. between the thighs) and the local thickness
///       (to the opposite side, e.g. of the hand), to 0 on the soles (within floorBand of
///       the lowest vertex), then eroded and smoothed so the envelope itself is smooth;
///       the area-weighted mean is removed in proportion to E.
///
/// The result is used at beta = 0: shapeDirs are zeroed (same size, so callers that
/// pass S coefficients still work), the joint regressor, faces, skin weights and part
/// labels are kept, so the joints regressed from the new template move with it.
/// Deterministic for a seed (own generator, no <random> distributions).

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "body/BodyModel.h"

namespace simulcap {

struct BodyPerturbationOptions {
  /// (a) Target area-weighted RMS of the normal displacement (metres).
  double surfaceRms = 0.008;
  /// (a) Cap of the displacement envelope (metres): no vertex moves further along its
  /// normal.
  double surfaceMax = 0.015;
  /// (a) Correlation length of the smooth noise (metres): total heat-diffusion time
  /// t = l^2 / 2, split into diffusionSteps implicit steps.
  double noiseLengthScale = 0.08;
  int diffusionSteps = 6;
  /// (a) The displacement direction is the vertex normal smoothed over this length
  /// (heat diffusion of the normal field, renormalised; metres), so a small crinkle of the
  /// mesh is not amplified into a fold; 0 = the plain area-weighted vertex normals.
  double normalSmoothing = 0.02;
  /// (a) Outward displacement is limited to this fraction of the gap to the surface in
  /// front of the vertex, inward displacement to this fraction of the thickness behind it
  /// (searched within surfaceMax / clearanceFraction * 1.2).
  double clearanceFraction = 0.25;
  /// (a) No displacement on the soles: the envelope rises smoothly from 0 at the lowest
  /// vertex to 1 at this height above it (metres).
  double floorBand = 0.03;
  /// (b) Relative length change of the first bone of each limb pair (upper arm, thigh):
  /// drawn with a random sign and a magnitude uniform in [0.5, 1] times this; the second
  /// bone (forearm, shin) changes so the limb length is kept. 0 = off.
  double proportionScale = 0.02;
  /// (b) Relative change of the torso's width (x); its depth (z) changes by the opposite
  /// amount; random sign and magnitude in [0.5, 1] times this. 0 = off.
  double torsoScale = 0.02;
};

/// @brief What perturbBody did (metres; RMS over vertices unless "area").
struct BodyPerturbationInfo {
  double surfaceRmsArea = 0;  ///< (a), area-weighted RMS
  double surfaceRms = 0;      ///< (a), per-vertex RMS
  double surfaceMax = 0;      ///< (a), max |d|
  double proportionRms = 0;   ///< (b), per-vertex RMS of the displacement
  double proportionMax = 0;   ///< (b), max
  double totalRms = 0;        ///< (a) + (b) against the model's template at beta
  double totalMax = 0;
  std::vector<double> boneScale;  ///< (b): 1 + e_k per joint (1 where unchanged)
  double torsoWidthScale = 1, torsoDepthScale = 1;
};

/// @brief A new body: @p model's rest template at shape @p beta (empty = mean) plus the
/// perturbations above; shapeDirs zeroed, name "<model.name>-perturbed-<seed>".
/// Throws std::invalid_argument if @p beta has a size other than 0 or model.shapeCount(),
/// or validateBodyModel(@p model) fails.
BodyModel perturbBody(const BodyModel& model, const Eigen::VectorXd& beta,
                      const BodyPerturbationOptions& options, std::uint32_t seed,
                      BodyPerturbationInfo* info = nullptr);

/// @brief RMS distance (metres, over vertices) from @p vertices to their least-squares fit
/// T + S beta by @p model's template and shape blend shapes (beta solved, no pose, no
/// translation unless @p fitTranslation); the fitted beta goes to @p betaOut. ~0 for any
/// member of the shape space. Throws std::invalid_argument on a vertex count mismatch.
double shapeSpaceResidual(const BodyModel& model, const std::vector<Vec3f>& vertices,
                          bool fitTranslation = false, Eigen::VectorXd* betaOut = nullptr);

}  // namespace simulcap
