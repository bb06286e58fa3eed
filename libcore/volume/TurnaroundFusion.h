#pragma once
/// @file TurnaroundFusion.h
/// @brief One turn-around frame after another into the canonical volumes (paper Sec. 3,
/// stage `fuse`): the canonical TSDF and parsing volume around the body posed at the first
/// frame, each frame's voxels warped by the skinning plus the embedded deformation fitted
/// to that frame. Set-up once (band, skins, deformation nodes, bindings), then fuse() per
/// frame: what simulcap-fuse, simulcap-oracle fuse and a streaming loop call.

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>
#include <openvdb/openvdb.h>

#include "body/BodyModel.h"
#include "body/Kinematics.h"
#include "body/Skeleton.h"
#include "camera/DepthImage.h"
#include "camera/PinholeCamera.h"
#include "mesh/TriMesh.h"
#include "volume/CanonicalTsdf.h"
#include "volume/EmbeddedDeformation.h"

namespace simulcap {

class Config;

struct TurnaroundFusionParams {
  CanonicalTsdfParams tsdf;
  EmbeddedDeformationParams deformation;
  DepthParams depth;            ///< the bilateral filter and normals of the view weight and the deformation
  bool viewWeight = true;       ///< weigh samples by the view angle (fuse.view_weight)
  bool observedSurfaceOnly = true;  ///< extract(): faces in observed cells only

  /// @brief From the `fuse` and `depth` sections; UsageError on values out of range.
  static TurnaroundFusionParams fromConfig(const Config& config);
};

/// @brief What one fuse() did, with its timings.
struct TurnaroundFrameStats {
  TsdfFrameStats integrate;
  DeformationFitStats deformation;  ///< zeros when the deformation is off or on the first frame
  double normalsMs = 0, deformMs = 0, integrateMs = 0;
};

/// @brief The volumes as grids and the surface (canonical main-camera coordinates).
struct FusedVolumes {
  openvdb::FloatGrid::Ptr distance, weight;        ///< the level set (sign flood-filled) and weights
  std::array<openvdb::FloatGrid::Ptr, 3> labels;   ///< upper, lower, skin frequencies
  openvdb::Vec3SGrid::Ptr color;
  TriMesh surface;  ///< the zero level set coloured by label (observed part only if so set)
};

class TurnaroundFusion {
 public:
  /// @brief The band around @p model posed at @p canonicalPose (world frame) moved by
  /// @p worldToMain: canonical main-camera coordinates. std::invalid_argument on bad params.
  TurnaroundFusion(const BodyModel& model, const BodyPose& canonicalPose, const Eigen::Matrix4d& worldToMain,
                   const TurnaroundFusionParams& params);

  /// @brief Fuses one frame: @p depth (CV_32FC1 metres, 0 = none; already restricted to
  /// the person), @p labels (CV_8UC1 parse labels) and @p color (CV_8UC3) of @p camera,
  /// the body at @p pose (world frame). The first call defines the canonical cloth (no
  /// deformation fit); later ones fit the deformation first.
  TurnaroundFrameStats fuse(const cv::Mat& depth, const cv::Mat& labels, const cv::Mat& color,
                            const BodyPose& pose, const PinholeCamera& camera);

  /// @brief The volumes and the surface as they stand.
  FusedVolumes extract() const;

  /// @brief Everything fuse() changes, flat (checkpoints), and its inverse; restore()
  /// throws std::invalid_argument for a state of another size.
  std::vector<float> state() const;
  void restore(const std::vector<float>& state);
  std::size_t stateSize() const;

  const CanonicalTsdf& tsdf() const { return tsdf_; }
  const TriMesh& canonicalBody() const { return canonicalBody_; }
  int nodeCount() const { return deform_ ? deform_->nodeCount() : 0; }
  int edgeCount() const { return deform_ ? static_cast<int>(deform_->edges().size()) : 0; }
  const TurnaroundFusionParams& params() const { return params_; }

 private:
  TurnaroundFusionParams params_;
  JointPositions rest_;
  BodyPose canonicalPose_;
  Eigen::Matrix4d worldToMain_;
  TriMesh canonicalBody_;
  CanonicalTsdf tsdf_;
  std::optional<EmbeddedDeformation> deform_;
  std::vector<NodeBinding> voxelBindings_;
};

}  // namespace simulcap
