#pragma once
/// @file ClothMotion.h
/// @brief How far the true cloth moves off the fusion's warp model during the turn-around
/// (simulcap-eval fuse): each garment vertex of the first frame carried to frame t by the
/// skinning of its nearest body point (CanonicalTsdf's warp, no deformation) against where
/// the cloth really is at t, measured along the live normal (what a surface fit sees).
/// A part of the cloth hidden at the first frame is first seen later, in the state the
/// cloth is in then: the share of such vertices within a tolerance of the warp's prediction
/// bounds how much of it skinning-warped fusion can put where the first frame's cloth was.

#include <vector>

#include <Eigen/Geometry>

#include "mesh/TriMesh.h"
#include "volume/CanonicalTsdf.h"

namespace simulcap {

struct ClothMotionStats {
  int vertices = 0;           ///< garment vertices
  int seenFirst = 0;          ///< ... facing the camera (incidence under the limit) at the first frame
  int seenLater = 0;          ///< ... hidden then, facing it at a later frame
  double laterFirstViewWithin = 0;   ///< share of seenLater within the tolerance at the first frame they face it
  double laterBestViewWithin = 0;  ///< ... at the best frame they face it
  std::vector<double> medianMm;  ///< per frame: median offset of the vertices facing the camera
  std::vector<double> p90Mm;     ///< ... and its 90th percentile
};

/// @brief The garment @p frames (one mesh per turn-around frame, the same topology, camera
/// coordinates with the camera at the origin looking down +z), @p body the body at the
/// first frame with @p bodySkins per vertex, @p warps per frame the 24 first-to-frame M_k
/// (relativeJointTransforms). Offsets within @p toleranceM count as within; facing means
/// incidence under @p maxIncidenceDeg. std::invalid_argument on sizes that differ.
ClothMotionStats measureClothMotion(const std::vector<TriMesh>& frames, const TriMesh& body,
                                    const std::vector<PointSkin>& bodySkins,
                                    const std::vector<std::vector<Eigen::Matrix<double, 3, 4>>>& warps,
                                    double toleranceM = 0.01, double maxIncidenceDeg = 70.0);

}  // namespace simulcap
