#pragma once
/// @file TrackParams.h
/// @brief The articulated body tracker's parameters (the "track" config section; paper
/// Sec. 4.1, Eq. 1-2 and the constants of Sec. 5).

#include <string>
#include <vector>

namespace simulcap {

class Config;

struct BodyTrackParams {
  int icpIterations = 6;                    ///< Sec. 5: 6 ICP iterations per frame
  double lambdaData = 1.0;                  ///< Sec. 5
  /// Sec. 5 gives 0.01 against DoubleFusion's data term; against ours (sums of squared
  /// metres over ~10k pairs) that prior outweighs the data (configs/default.jsonc).
  double lambdaPrior = 0.001;
  /// Sec. 5: lambda_inter = 1.0 for the first 3 iterations and 10.0 for the rest; one value
  /// per ICP iteration (the last repeats if there are more iterations).
  std::vector<double> lambdaBehind{1.0, 1.0, 1.0, 10.0, 10.0, 10.0};
  double behindSigmaM = 0.005;     ///< Eq. 2's sigma: target depth behind the observation
  double behindMarginM = 0.005;    ///< a vertex in front of the depth by more interpenetrates
  double behindMaxM = 0.04;        ///< ... and by no more than this (else misplaced part)
  int behindSearchPx = 2;          ///< u_c: nearest depth point in this window around v_b
  double dataMaxDistanceM = 0.20;  ///< projective pairs farther apart are dropped
  double dataOccludedM = 0.05;     ///< ... and those with the vertex this far behind the depth
  double coarseMaxDistanceM = 0.5; ///< the data gate of fit()'s root stage (a wider search)
  double dataMinNormalCos = 0.7;   ///< ... and those whose normals differ by more than 45 deg
  double robustScaleM = 0.01;      ///< Huber scale of the point-to-plane residual
  /// A depth pixel is explained by a vertex within this of its plane (and twice this of it).
  double explainedM = 0.03;
  int depthToModelStep = 2;        ///< depth-to-model pairs every this many pixels (0 = none)
  double visibilityToleranceM = 0.01;  ///< a vertex is visible within this of the z-buffer
  double damping = 1e-6;           ///< Levenberg: H_ii += damping * H_ii + 1e-12
  /// A joint whose subtree holds fewer data pairs than this gets no increment (0 = off).
  int minObservedPairs = 20;
  bool freezeHands = true;  ///< the hands are outside the prior: no increment
  /// Shape initialisation (BodyTracker::fitWithShape): the Gaussian prior's weight on
  /// |beta|^2 (beta in population sd, against the data's m^2), the Levenberg-Marquardt
  /// iterations over pose and shape, the largest shape step of one iteration and the clamp
  /// of each coefficient (sd).
  double lambdaShape = 1e-4;
  int shapeIterations = 40;
  double shapeStepSd = 0.25;
  double shapeLimitSd = 3.0;

  static BodyTrackParams fromConfig(const Config& config);
  /// @brief lambda_behind of ICP iteration @p it (0-based; the last value repeats).
  double lambdaBehindAt(int it) const;
  /// @brief Empty when usable, else the problem naming the config key.
  std::string validate() const;
};

}  // namespace simulcap
