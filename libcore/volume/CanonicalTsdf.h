#pragma once
/// @file CanonicalTsdf.h
/// @brief The canonical TSDF and parsing volume of the turn-around (paper Sec. 3; issue 15),
/// fused from depth frames warped by the body's skinning.
///
/// Canonical frame: the main camera's coordinates at the first turn-around frame (the frame
/// of gt/canonical/). The band: every voxel within bandOutsideM outside and bandInsideM
/// inside the canonical body (OpenVDB meshToVolume, with the closest-triangle grid), set up
/// once. Each band voxel takes the skinning of the nearest vertex of its closest body
/// triangle, so it moves with the body: at frame t it lies at
///
///   x_t = sum_k w_k M_k x,   M_k = A_k(theta_t) A_k(theta_0)^-1   (in canonical coordinates)
///
/// (the paper warps by the tracked non-rigid motion; skinning alone is a documented
/// deviation). Per frame, projectively (as KinectFusion and vdbfusion): x_t projects to pixel
/// p with depth d; sdf = d - z(x_t) (> 0 in front of the surface); voxels more than the
/// truncation behind it are left alone (hidden); tsdf = min(sdf, truncation); a running
/// average with the weight
///
///   w = max(n_p . r, minViewCos) * (referenceDepthM / d)^2
///
/// (n_p the depth's normal at p, r the unit ray towards the camera: grazing views and far
/// pixels count less; without normals the first factor is 1), the accumulated weight capped
/// at maxWeight. Voxels within half the truncation of the surface also add w to the frequency
/// of the pixel's garment label (parse labels 1..3) and to a weighted running average of the
/// pixel's colour: the parsing volume.
///
/// Flat arrays over the band voxels, prepared once; the per-frame loop is a TBB loop over
/// them (each voxel independent: the same result for any thread count). Hand-written for
/// speed: a per-voxel OpenVDB accessor walk would cost more than the update itself.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <vector>

#include <openvdb/openvdb.h>

#include "camera/PinholeCamera.h"
#include "mesh/TriMesh.h"

namespace simulcap {

struct CanonicalTsdfParams {
  double voxelM = 0.005;          ///< voxel edge
  double truncationM = 0.02;      ///< |tsdf| <= this
  double bandOutsideM = 0.06;     ///< the band reaches this far outside the body (the clothes)
  double bandInsideM = 0.02;      ///< ... and this far inside it
  double minViewCos = 0.1;        ///< floor of the view-angle factor of the weight
  double referenceDepthM = 2.5;   ///< the distance at which the distance factor is 1
  double maxWeight = 100.0;       ///< cap of a voxel's accumulated weight
};

/// @brief Skinning of one point: up to 4 joints and weights (summing to 1).
struct PointSkin {
  std::array<std::uint8_t, 4> joints{};
  std::array<float, 4> weights{};
};

/// @brief What one integrate() call did.
struct TsdfFrameStats {
  int updated = 0;    ///< voxels whose distance was updated
  int labelled = 0;   ///< ... of which near enough the surface to vote a label
  int outside = 0;    ///< voxels projecting outside the image, behind the camera or onto no depth
};

class CanonicalTsdf {
 public:
  /// @brief The band around @p body (canonical coordinates, closed, counter-clockwise from
  /// outside) with @p skin per body vertex. std::invalid_argument on sizes that differ or an
  /// empty mesh.
  CanonicalTsdf(const TriMesh& body, const std::vector<PointSkin>& skin, const CanonicalTsdfParams& params);

  /// @brief Fuses one frame: @p warps the 24 canonical-to-frame transforms M_k (3 x 4,
  /// canonical coordinates), @p depth (CV_32FC1 metres, 0 = none) of @p camera in the same
  /// coordinates, @p normals (CV_32FC3 camera-frame unit normals facing the camera, or empty),
  /// @p labels (CV_8UC1 garment labels, or empty), @p color (CV_8UC3 BGR, or empty).
  /// @p displacement (or null): a canonical offset per voxel added before the skinning (the
  /// embedded deformation's d(x): x_t = A(x) (x + d(x))).
  TsdfFrameStats integrate(const std::vector<Eigen::Matrix<double, 3, 4>>& warps, const cv::Mat& depth,
                           const PinholeCamera& camera, const cv::Mat& normals = cv::Mat(),
                           const cv::Mat& labels = cv::Mat(), const cv::Mat& color = cv::Mat(),
                           const std::vector<Eigen::Vector3f>* displacement = nullptr);

  /// @brief The observed voxels near the fused surface: weight at least @p minWeight and
  /// |tsdf| at most @p maxAbsM, in voxel order (the embedded deformation's data points).
  std::vector<int> surfaceVoxels(float maxAbsM, float minWeight) const;
  /// @brief The fused surface point of voxel @p i: its centre moved by -tsdf along
  /// normal(i).
  Eigen::Vector3f surfacePoint(int i) const { return centres_[i] - tsdf_[i] * normals_[i]; }
  /// @brief The outward normal of voxel @p i's closest body triangle (canonical).
  const Eigen::Vector3f& normal(int i) const { return normals_[i]; }
  const std::vector<Eigen::Vector3f>& centres() const { return centres_; }
  const std::vector<PointSkin>& skins() const { return skins_; }

  int voxelCount() const { return static_cast<int>(coords_.size()); }
  const CanonicalTsdfParams& params() const { return params_; }
  const openvdb::math::Transform::Ptr& transform() const { return transform_; }

  /// @brief The fused distance (metres) as a level set: observed voxels active, background
  /// +truncation, and the sign flood-filled beyond the band (openvdb::tools::signedFloodFill)
  /// so that inside and outside are defined everywhere. Name "tsdf".
  openvdb::FloatGrid::Ptr distanceGrid() const;
  /// @brief The accumulated weights of the observed voxels. Name "weight".
  openvdb::FloatGrid::Ptr weightGrid() const;
  /// @brief The label frequency (summed weight) of label @p label (1 upper, 2 lower, 3 skin).
  /// Names "upper", "lower", "skin".
  openvdb::FloatGrid::Ptr labelGrid(int label) const;
  /// @brief The fused colour (RGB in [0, 1]) of voxels with a label vote. Name "color".
  openvdb::Vec3SGrid::Ptr colorGrid() const;

  /// @brief Per-voxel state for checkpoints (distance, weight, 3 label frequencies, colour
  /// sum 3, colour weight: 9 floats a voxel, voxel order) and its restore.
  std::vector<float> state() const;
  void restore(const std::vector<float>& state);

  /// @brief The index-space coordinate and canonical centre of band voxel @p i (tests).
  openvdb::Coord coord(int i) const { return coords_[i]; }
  Eigen::Vector3f centre(int i) const { return centres_[i]; }
  const PointSkin& skin(int i) const { return skins_[i]; }
  float distance(int i) const { return tsdf_[i]; }
  float weight(int i) const { return weight_[i]; }
  float labelFrequency(int i, int label) const { return labels_[3 * i + label - 1]; }

 private:
  CanonicalTsdfParams params_;
  openvdb::math::Transform::Ptr transform_;
  std::vector<openvdb::Coord> coords_;
  std::vector<Eigen::Vector3f> centres_, normals_;
  std::vector<PointSkin> skins_;
  std::vector<float> tsdf_, weight_, labels_, colorSum_, colorWeight_;
};

/// @brief The zero level set of @p tsdf as a mesh (levelSetMesh), each vertex coloured by
/// the most frequent label of @p labels (upper, lower, skin grids) at its nearest voxel
/// (image/Colorize.h labelColor; none voted: label 0's colour).
TriMesh labelledLevelSet(const openvdb::FloatGrid& tsdf, const std::array<openvdb::FloatGrid::Ptr, 3>& labels);

/// @brief The faces of @p levelSet (a mesh of the distance grid, same transform as
/// @p weight) whose vertices lie in observed cells: every one of the 8 voxels around each
/// vertex has weight > 0. The level set also runs along the border between observed voxels
/// and unobserved ones (the background +truncation outside, the flood-filled inside), a
/// wall no depth ever saw (e.g. under the feet, where fuse.floor_clearance_m leaves the
/// depth out); this drops it. Unreferenced vertices are removed, colours and normals kept.
TriMesh observedPart(const TriMesh& levelSet, const openvdb::FloatGrid& weight);

}  // namespace simulcap
