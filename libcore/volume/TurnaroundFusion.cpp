#include "volume/TurnaroundFusion.h"

#include <chrono>
#include <stdexcept>

#include "base/Error.h"
#include "body/BodyMesh.h"
#include "body/BodyModelIO.h"
#include "camera/DepthFilter.h"
#include "camera/PointCloud.h"
#include "config/Config.h"
#include "volume/BodyWarp.h"

namespace simulcap {

namespace {

double msSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

TriMesh canonicalBodyOf(const BodyModel& model, const BodyPose& pose, const Eigen::Matrix4d& worldToMain) {
  return transformMesh(posedBodyMesh(model, pose, Eigen::VectorXd()), worldToMain.cast<float>());
}

}  // namespace

TurnaroundFusionParams TurnaroundFusionParams::fromConfig(const Config& c) {
  TurnaroundFusionParams p;
  CanonicalTsdfParams& t = p.tsdf;
  t.voxelM = c.get<double>("fuse.voxel_m");
  t.truncationM = c.get<double>("fuse.truncation_m");
  t.bandOutsideM = c.get<double>("fuse.band_outside_m");
  t.bandInsideM = c.get<double>("fuse.band_inside_m");
  t.minViewCos = c.get<double>("fuse.min_view_cos");
  t.referenceDepthM = c.get<double>("fuse.reference_depth_m");
  t.maxWeight = c.get<double>("fuse.max_weight");
  if (!(t.voxelM > 0) || !(t.truncationM > 0) || !(t.bandOutsideM > 0) || !(t.bandInsideM > 0) ||
      !(t.referenceDepthM > 0) || !(t.maxWeight > 0)) {
    throw UsageError("config: fuse.voxel_m, truncation_m, band_*_m, reference_depth_m and max_weight must be > 0");
  }
  p.deformation = EmbeddedDeformationParams::fromConfig(c);
  if (const std::string problem = p.deformation.validate(); !problem.empty()) throw UsageError("config: " + problem);
  p.depth = DepthParams::fromConfig(c);
  p.viewWeight = c.get<bool>("fuse.view_weight");
  p.observedSurfaceOnly = c.get<bool>("fuse.observed_surface_only");
  return p;
}

TurnaroundFusion::TurnaroundFusion(const BodyModel& model, const BodyPose& canonicalPose,
                                   const Eigen::Matrix4d& worldToMain, const TurnaroundFusionParams& params)
    : params_(params),
      rest_(bodyRestJoints(model)),
      canonicalPose_(canonicalPose),
      worldToMain_(worldToMain),
      canonicalBody_(canonicalBodyOf(model, canonicalPose, worldToMain)),
      tsdf_(canonicalBody_, pointSkinsOf(model), params.tsdf) {
  if (params_.deformation.enabled) {
    deform_.emplace(canonicalBody_, pointSkinsOf(model), params_.deformation);
    voxelBindings_ = deform_->bind(tsdf_.centres(), tsdf_.skins());  // every band voxel, once
  }
}

TurnaroundFrameStats TurnaroundFusion::fuse(const cv::Mat& depth, const cv::Mat& labels, const cv::Mat& color,
                                            const BodyPose& pose, const PinholeCamera& camera) {
  TurnaroundFrameStats stats;
  const auto t0 = std::chrono::steady_clock::now();
  const auto warps = relativeJointTransforms(rest_, canonicalPose_, pose, worldToMain_);
  // The view-angle factor's and the deformation's normals from the bilateral-filtered depth
  // (the sensor's 1 cm noise at 2.5 m over 5 mm pixels leaves raw normals meaningless).
  const bool needNormals = params_.viewWeight || deform_;
  const cv::Mat filtered = needNormals ? bilateralFilterDepth(depth, params_.depth) : cv::Mat();
  const cv::Mat normals = needNormals ? normalMap(filtered, camera, params_.depth) : cv::Mat();
  stats.normalsMs = msSince(t0);
  const auto t1 = std::chrono::steady_clock::now();
  std::vector<Eigen::Vector3f> displacement;
  if (deform_) {
    // The first frame defines the canonical cloth: nothing fused yet, fitToSurface fits nothing.
    stats.deformation = deform_->fitToSurface(tsdf_, voxelBindings_, warps, filtered, normals, camera);
    displacement = deform_->displacements(voxelBindings_);
  }
  stats.deformMs = msSince(t1);
  const auto t2 = std::chrono::steady_clock::now();
  stats.integrate = tsdf_.integrate(warps, depth, camera, params_.viewWeight ? normals : cv::Mat(), labels, color,
                                    deform_ ? &displacement : nullptr);
  stats.integrateMs = msSince(t2);
  return stats;
}

FusedVolumes TurnaroundFusion::extract() const {
  FusedVolumes v;
  v.distance = tsdf_.distanceGrid();
  v.weight = tsdf_.weightGrid();
  v.labels = {tsdf_.labelGrid(1), tsdf_.labelGrid(2), tsdf_.labelGrid(3)};
  v.color = tsdf_.colorGrid();
  const TriMesh levelSet = labelledLevelSet(*v.distance, v.labels);
  v.surface = params_.observedSurfaceOnly ? observedPart(levelSet, *v.weight) : levelSet;
  return v;
}

std::size_t TurnaroundFusion::stateSize() const {
  return 9 * static_cast<std::size_t>(tsdf_.voxelCount()) + 3 * static_cast<std::size_t>(nodeCount());
}

std::vector<float> TurnaroundFusion::state() const {
  std::vector<float> state = tsdf_.state();
  if (deform_)
    for (const Eigen::Vector3f& t : deform_->translations()) state.insert(state.end(), t.data(), t.data() + 3);
  return state;
}

void TurnaroundFusion::restore(const std::vector<float>& state) {
  if (state.size() != stateSize()) throw std::invalid_argument("a state of another band or deformation");
  const std::size_t at = 9 * static_cast<std::size_t>(tsdf_.voxelCount());
  if (deform_) {
    std::vector<Eigen::Vector3f> t(deform_->nodeCount());
    for (int j = 0; j < deform_->nodeCount(); ++j) t[j] = Eigen::Vector3f(state[at + 3 * j], state[at + 3 * j + 1], state[at + 3 * j + 2]);
    deform_->setTranslations(t);
  }
  tsdf_.restore(std::vector<float>(state.begin(), state.begin() + at));
}

}  // namespace simulcap
