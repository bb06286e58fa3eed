#include "volume/CanonicalTsdf.h"

#include <Eigen/Geometry>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/SignedFloodFill.h>

#include "image/Colorize.h"
#include "volume/Envelope.h"

namespace simulcap {

namespace {

/// @brief A grid of the observed voxels (weight > 0) holding @p value(i).
template <class GridT, class Value>
typename GridT::Ptr observedGrid(const std::vector<openvdb::Coord>& coords, const std::vector<float>& weight,
                                 const openvdb::math::Transform::Ptr& transform,
                                 typename GridT::ValueType background, const Value& value) {
  typename GridT::Ptr grid = GridT::create(background);
  grid->setTransform(transform->copy());
  auto acc = grid->getAccessor();
  for (std::size_t i = 0; i < coords.size(); ++i) {
    if (weight[i] > 0.0f) acc.setValue(coords[i], value(i));
  }
  return grid;
}

}  // namespace

CanonicalTsdf::CanonicalTsdf(const TriMesh& body, const std::vector<PointSkin>& skin, const CanonicalTsdfParams& p)
    : params_(p) {
  if (body.vertices.empty() || body.faces.empty()) throw std::invalid_argument("CanonicalTsdf: empty body mesh");
  if (skin.size() != body.vertices.size()) throw std::invalid_argument("CanonicalTsdf: one skin per body vertex");
  if (!(p.voxelM > 0) || !(p.truncationM > 0) || !(p.bandOutsideM > 0) || !(p.bandInsideM > 0)) {
    throw std::invalid_argument("CanonicalTsdf: voxel, truncation and band must be > 0");
  }
  transform_ = openvdb::math::Transform::createLinearTransform(p.voxelM);
  std::vector<openvdb::Vec3s> points;
  points.reserve(body.vertices.size());
  for (const Vec3f& v : body.vertices) {
    const openvdb::Vec3d index = transform_->worldToIndex(openvdb::Vec3d(v.x(), v.y(), v.z()));
    points.emplace_back(static_cast<float>(index.x()), static_cast<float>(index.y()), static_cast<float>(index.z()));
  }
  std::vector<openvdb::Vec3I> triangles;
  triangles.reserve(body.faces.size());
  for (const Vec3i& f : body.faces) triangles.emplace_back(f[0], f[1], f[2]);
  openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> mesh(points, triangles);
  openvdb::Int32Grid closest;
  const openvdb::FloatGrid::Ptr band = openvdb::tools::meshToVolume<openvdb::FloatGrid>(
      mesh, *transform_, static_cast<float>(p.bandOutsideM / p.voxelM), static_cast<float>(p.bandInsideM / p.voxelM), 0,
      &closest);
  const auto closestAcc = closest.getConstAccessor();
  for (auto it = band->cbeginValueOn(); it; ++it) {  // OpenVDB's order: deterministic
    const openvdb::Coord c = it.getCoord();
    const int face = closestAcc.getValue(c);
    if (face < 0 || face >= static_cast<int>(body.faces.size())) continue;
    const openvdb::Vec3d w = transform_->indexToWorld(c);
    const Eigen::Vector3f x(static_cast<float>(w.x()), static_cast<float>(w.y()), static_cast<float>(w.z()));
    int nearest = body.faces[face][0];
    for (int k = 1; k < 3; ++k) {
      const int v = body.faces[face][k];
      if ((body.vertices[v] - x).squaredNorm() < (body.vertices[nearest] - x).squaredNorm()) nearest = v;
    }
    const Vec3i& t = body.faces[face];
    const Eigen::Vector3f n = (body.vertices[t[1]] - body.vertices[t[0]]).cross(body.vertices[t[2]] - body.vertices[t[0]]);
    coords_.push_back(c);
    centres_.push_back(x);
    normals_.push_back(n.squaredNorm() > 0.0f ? Eigen::Vector3f(n.normalized()) : Eigen::Vector3f::Zero());
    skins_.push_back(skin[nearest]);
  }
  const std::size_t n = coords_.size();
  tsdf_.assign(n, static_cast<float>(p.truncationM));
  weight_.assign(n, 0.0f);
  labels_.assign(3 * n, 0.0f);
  colorSum_.assign(3 * n, 0.0f);
  colorWeight_.assign(n, 0.0f);
}

TsdfFrameStats CanonicalTsdf::integrate(const std::vector<Eigen::Matrix<double, 3, 4>>& warps, const cv::Mat& depth,
                                        const PinholeCamera& camera, const cv::Mat& normals, const cv::Mat& labels,
                                        const cv::Mat& color, const std::vector<Eigen::Vector3f>* displacement) {
  if (depth.type() != CV_32FC1 || depth.cols != camera.width || depth.rows != camera.height) {
    throw std::invalid_argument("CanonicalTsdf::integrate: depth must be CV_32FC1 of the camera's size");
  }
  if ((!normals.empty() && (normals.type() != CV_32FC3 || normals.size() != depth.size())) ||
      (!labels.empty() && (labels.type() != CV_8UC1 || labels.size() != depth.size())) ||
      (!color.empty() && (color.type() != CV_8UC3 || color.size() != depth.size()))) {
    throw std::invalid_argument("CanonicalTsdf::integrate: normals, labels or colour of another type or size");
  }
  if (displacement && displacement->size() != coords_.size()) {
    throw std::invalid_argument("CanonicalTsdf::integrate: one displacement per voxel");
  }
  std::array<Eigen::Matrix<float, 3, 4>, 256> M;  // indexed by the joints' uint8
  for (std::size_t k = 0; k < M.size(); ++k) M[k].setZero();
  for (std::size_t k = 0; k < warps.size() && k < M.size(); ++k) M[k] = warps[k].cast<float>();
  const float trunc = static_cast<float>(params_.truncationM), near = 0.5f * trunc;
  const float fx = static_cast<float>(camera.fx), fy = static_cast<float>(camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);
  const float minCos = static_cast<float>(params_.minViewCos), ref = static_cast<float>(params_.referenceDepthM);
  const float maxW = static_cast<float>(params_.maxWeight);
  struct Counts {
    int updated = 0, labelled = 0, outside = 0;
  };
  tbb::enumerable_thread_specific<Counts> counts;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, coords_.size(), 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    Counts& c = counts.local();
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const PointSkin& s = skins_[i];
      Eigen::Matrix<float, 3, 4> A = s.weights[0] * M[s.joints[0]];
      for (int k = 1; k < 4; ++k) {
        if (s.weights[k] > 0.0f) A += s.weights[k] * M[s.joints[k]];
      }
      const Eigen::Vector3f p = displacement ? Eigen::Vector3f(centres_[i] + (*displacement)[i]) : centres_[i];
      const Eigen::Vector3f x = A.leftCols<3>() * p + A.col(3);
      if (!(x.z() > 1e-6f)) { ++c.outside; continue; }
      const int u = static_cast<int>(std::lround(fx * x.x() / x.z() + cx));
      const int v = static_cast<int>(std::lround(fy * x.y() / x.z() + cy));
      if (u < 0 || v < 0 || u >= camera.width || v >= camera.height) { ++c.outside; continue; }
      const float d = depth.at<float>(v, u);
      if (!(d > 0.0f)) { ++c.outside; continue; }
      const float sdf = d - x.z();
      if (sdf < -trunc) continue;  // hidden behind the surface
      float w = (ref / d) * (ref / d);
      if (!normals.empty()) {
        const cv::Vec3f n = normals.at<cv::Vec3f>(v, u);
        const Eigen::Vector3f ray = -x.normalized();
        w *= std::max(minCos, n[0] * ray.x() + n[1] * ray.y() + n[2] * ray.z());
      }
      const float value = std::min(sdf, trunc);
      const float W = weight_[i];
      tsdf_[i] = (tsdf_[i] * W + value * w) / (W + w);
      weight_[i] = std::min(W + w, maxW);
      ++c.updated;
      if (std::abs(sdf) > near) continue;
      if (!labels.empty()) {
        const int l = labels.at<std::uint8_t>(v, u);
        if (l >= 1 && l <= 3) labels_[3 * i + l - 1] += w, ++c.labelled;
      }
      if (!color.empty()) {
        const cv::Vec3b bgr = color.at<cv::Vec3b>(v, u);
        for (int k = 0; k < 3; ++k) colorSum_[3 * i + k] += w * bgr[2 - k] / 255.0f;
        colorWeight_[i] += w;
      }
    }
  });
  TsdfFrameStats stats;
  for (const Counts& c : counts) stats.updated += c.updated, stats.labelled += c.labelled, stats.outside += c.outside;
  return stats;
}

std::vector<int> CanonicalTsdf::surfaceVoxels(float maxAbsM, float minWeight) const {
  std::vector<int> out;
  for (std::size_t i = 0; i < coords_.size(); ++i) {
    if (weight_[i] >= minWeight && weight_[i] > 0.0f && std::abs(tsdf_[i]) <= maxAbsM) out.push_back(static_cast<int>(i));
  }
  return out;
}

openvdb::FloatGrid::Ptr CanonicalTsdf::distanceGrid() const {
  openvdb::FloatGrid::Ptr grid = observedGrid<openvdb::FloatGrid>(
      coords_, weight_, transform_, static_cast<float>(params_.truncationM), [&](std::size_t i) { return tsdf_[i]; });
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  grid->setName("tsdf");
  openvdb::tools::signedFloodFill(grid->tree());
  return grid;
}

openvdb::FloatGrid::Ptr CanonicalTsdf::weightGrid() const {
  openvdb::FloatGrid::Ptr grid =
      observedGrid<openvdb::FloatGrid>(coords_, weight_, transform_, 0.0f, [&](std::size_t i) { return weight_[i]; });
  grid->setName("weight");
  return grid;
}

openvdb::FloatGrid::Ptr CanonicalTsdf::labelGrid(int label) const {
  if (label < 1 || label > 3) throw std::invalid_argument("CanonicalTsdf::labelGrid: label 1..3");
  openvdb::FloatGrid::Ptr grid = observedGrid<openvdb::FloatGrid>(
      coords_, weight_, transform_, 0.0f, [&](std::size_t i) { return labels_[3 * i + label - 1]; });
  static const char* names[] = {"upper", "lower", "skin"};
  grid->setName(names[label - 1]);
  return grid;
}

openvdb::Vec3SGrid::Ptr CanonicalTsdf::colorGrid() const {
  openvdb::Vec3SGrid::Ptr grid = observedGrid<openvdb::Vec3SGrid>(
      coords_, colorWeight_, transform_, openvdb::Vec3s(0.0f), [&](std::size_t i) {
        const float w = colorWeight_[i];
        return openvdb::Vec3s(colorSum_[3 * i] / w, colorSum_[3 * i + 1] / w, colorSum_[3 * i + 2] / w);
      });
  grid->setName("color");
  return grid;
}

std::vector<float> CanonicalTsdf::state() const {
  const std::size_t n = coords_.size();
  std::vector<float> s;
  s.reserve(9 * n);
  s.insert(s.end(), tsdf_.begin(), tsdf_.end());
  s.insert(s.end(), weight_.begin(), weight_.end());
  s.insert(s.end(), labels_.begin(), labels_.end());
  s.insert(s.end(), colorSum_.begin(), colorSum_.end());
  s.insert(s.end(), colorWeight_.begin(), colorWeight_.end());
  return s;
}

void CanonicalTsdf::restore(const std::vector<float>& s) {
  const std::size_t n = coords_.size();
  if (s.size() != 9 * n) throw std::invalid_argument("CanonicalTsdf::restore: a state of another band");
  auto at = s.begin();
  std::copy(at, at + n, tsdf_.begin()), at += n;
  std::copy(at, at + n, weight_.begin()), at += n;
  std::copy(at, at + 3 * n, labels_.begin()), at += 3 * n;
  std::copy(at, at + 3 * n, colorSum_.begin()), at += 3 * n;
  std::copy(at, at + n, colorWeight_.begin());
}

TriMesh labelledLevelSet(const openvdb::FloatGrid& tsdf, const std::array<openvdb::FloatGrid::Ptr, 3>& labels) {
  TriMesh m = levelSetMesh(tsdf);
  for (const Vec3f& v : m.vertices) {
    const openvdb::Coord c = openvdb::Coord::round(tsdf.transform().worldToIndex(openvdb::Vec3d(v.x(), v.y(), v.z())));
    int best = 0;
    float most = 0.0f;
    for (int l = 0; l < 3; ++l) {
      const float f = labels[l]->tree().getValue(c);
      if (f > most) most = f, best = l + 1;
    }
    const cv::Vec3b bgr = labelColor(best);
    m.colors.push_back(Rgb8{bgr[2], bgr[1], bgr[0]});
  }
  return m;
}

TriMesh observedPart(const TriMesh& levelSet, const openvdb::FloatGrid& weight) {
  const auto acc = weight.getConstAccessor();
  const openvdb::math::Transform& xf = weight.transform();
  std::vector<char> observed(levelSet.vertices.size(), 1);
  for (std::size_t i = 0; i < levelSet.vertices.size(); ++i) {
    const Vec3f& v = levelSet.vertices[i];
    const openvdb::Vec3d q = xf.worldToIndex(openvdb::Vec3d(v.x(), v.y(), v.z()));
    const openvdb::Coord lo(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                            static_cast<int>(std::floor(q.z())));
    for (int k = 0; k < 8 && observed[i]; ++k) {
      if (!(acc.getValue(lo.offsetBy(k & 1, (k >> 1) & 1, (k >> 2) & 1)) > 0.0f)) observed[i] = 0;
    }
  }
  TriMesh out;
  std::vector<int> index(levelSet.vertices.size(), -1);
  for (const Vec3i& f : levelSet.faces) {
    if (!observed[f[0]] || !observed[f[1]] || !observed[f[2]]) continue;
    Vec3i g;
    for (int k = 0; k < 3; ++k) {
      if (index[f[k]] < 0) {
        index[f[k]] = static_cast<int>(out.vertices.size());
        out.vertices.push_back(levelSet.vertices[f[k]]);
        if (levelSet.hasColors()) out.colors.push_back(levelSet.colors[f[k]]);
        if (!levelSet.normals.empty()) out.normals.push_back(levelSet.normals[f[k]]);
      }
      g[k] = index[f[k]];
    }
    out.faces.push_back(g);
  }
  return out;
}

}  // namespace simulcap
