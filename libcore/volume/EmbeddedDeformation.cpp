#include "volume/EmbeddedDeformation.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <tuple>

#include "config/Config.h"
#include "body/Skeleton.h"

namespace simulcap {

namespace {

/// @brief The skinning transform A = sum_k w_k M_k of @p s.
Eigen::Matrix<double, 3, 4> blend(const PointSkin& s, const std::vector<Eigen::Matrix<double, 3, 4>>& M) {
  Eigen::Matrix<double, 3, 4> A = Eigen::Matrix<double, 3, 4>::Zero();
  for (int k = 0; k < 4; ++k) {
    if (s.weights[k] > 0.0f) A += static_cast<double>(s.weights[k]) * M[s.joints[k]];
  }
  return A;
}

/// @brief Per node, the (point, weight) entries of the bindings that name it: the transpose
/// of the bindings, in point order (CSR).
struct NodePoints {
  std::vector<int> start, point;
  std::vector<float> weight;
};

NodePoints transposeBindings(const std::vector<NodeBinding>& bindings, int nodes) {
  NodePoints t;
  t.start.assign(static_cast<std::size_t>(nodes) + 1, 0);
  for (const NodeBinding& b : bindings)
    for (int j : b.nodes)
      if (j >= 0) ++t.start[j + 1];
  for (int j = 0; j < nodes; ++j) t.start[j + 1] += t.start[j];
  t.point.resize(t.start.back());
  t.weight.resize(t.start.back());
  std::vector<int> fill(t.start.begin(), t.start.end() - 1);
  for (std::size_t i = 0; i < bindings.size(); ++i)
    for (int s = 0; s < 4; ++s)
      if (const int j = bindings[i].nodes[s]; j >= 0) {
        t.point[fill[j]] = static_cast<int>(i);
        t.weight[fill[j]++] = bindings[i].weights[s];
      }
  return t;
}

}  // namespace

int dominantJoint(const PointSkin& skin) {
  int best = 0;
  for (int k = 1; k < 4; ++k) {
    if (skin.weights[k] > skin.weights[best]) best = k;
  }
  return skin.joints[best];
}

EmbeddedDeformationParams EmbeddedDeformationParams::fromConfig(const Config& c) {
  EmbeddedDeformationParams p;
  p.enabled = c.get<bool>("fuse.deformation.enabled");
  p.nodeSpacingM = c.get<double>("fuse.deformation.node_spacing_m");
  p.nodesPerPoint = c.get<int>("fuse.deformation.nodes_per_point");
  p.graphNeighbours = c.get<int>("fuse.deformation.graph_neighbours");
  p.iterations = c.get<int>("fuse.deformation.icp_iterations");
  p.maxDistanceM = c.get<double>("fuse.deformation.max_distance_m");
  p.minNormalCos = c.get<double>("fuse.deformation.min_normal_cos");
  p.robustScaleM = c.get<double>("fuse.deformation.robust_scale_m");
  p.lambdaSmooth = c.get<double>("fuse.deformation.lambda_smooth");
  p.lambdaTemporal = c.get<double>("fuse.deformation.lambda_temporal");
  p.lambdaZero = c.get<double>("fuse.deformation.lambda_zero");
  p.lambdaSkin = c.get<double>("fuse.deformation.lambda_skin");
  p.maxCgIterations = c.get<int>("fuse.deformation.max_cg_iterations");
  p.cgTolerance = c.get<double>("fuse.deformation.cg_tolerance");
  return p;
}

std::string EmbeddedDeformationParams::validate() const {
  if (!(nodeSpacingM > 0)) return "fuse.deformation.node_spacing_m must be > 0";
  if (nodesPerPoint < 1 || nodesPerPoint > 4) return "fuse.deformation.nodes_per_point must be 1..4";
  if (graphNeighbours < 1) return "fuse.deformation.graph_neighbours must be >= 1";
  if (iterations < 0) return "fuse.deformation.icp_iterations must be >= 0";
  if (!(maxDistanceM > 0)) return "fuse.deformation.max_distance_m must be > 0";
  if (!(minNormalCos >= -1 && minNormalCos <= 1)) return "fuse.deformation.min_normal_cos must be in [-1, 1]";
  if (!(robustScaleM > 0)) return "fuse.deformation.robust_scale_m must be > 0";
  if (!(lambdaSmooth >= 0) || !(lambdaTemporal >= 0) || !(lambdaZero >= 0) || !(lambdaSkin >= 0)) {
    return "fuse.deformation.lambda_* must be >= 0";
  }
  if (!(lambdaTemporal + lambdaZero > 0)) {
    return "fuse.deformation.lambda_temporal + lambda_zero must be > 0 (an unseen node needs a value)";
  }
  if (maxCgIterations < 1 || !(cgTolerance > 0)) return "fuse.deformation.max_cg_iterations and cg_tolerance must be > 0";
  return {};
}

bool EmbeddedDeformation::compatible(int node, int point) {
  return node == point || kJointParents[node] == point || kJointParents[point] == node;
}

EmbeddedDeformation::EmbeddedDeformation(const TriMesh& body, const std::vector<PointSkin>& skin,
                                         const EmbeddedDeformationParams& params)
    : params_(params) {
  if (body.vertices.empty()) throw std::invalid_argument("EmbeddedDeformation: empty body mesh");
  if (skin.size() != body.vertices.size()) throw std::invalid_argument("EmbeddedDeformation: one skin per body vertex");
  if (const std::string problem = params.validate(); !problem.empty()) throw std::invalid_argument(problem);
  const float s = static_cast<float>(params.nodeSpacingM);
  // Nodes: per cell of a grid of spacing s, the vertex nearest the cell's centre (ties: the
  // lower index), cells in key order.
  Eigen::Vector3f lo = body.vertices.front(), hi = lo;
  for (const Vec3f& v : body.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  std::map<std::array<int, 3>, int> pick;
  for (int i = 0; i < static_cast<int>(body.vertices.size()); ++i) {
    const Eigen::Vector3f q = (body.vertices[i] - lo) / s;
    const std::array<int, 3> key{static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                                 static_cast<int>(std::floor(q.z()))};
    const Eigen::Vector3f centre = lo + s * (Eigen::Vector3f(key[0], key[1], key[2]) + Eigen::Vector3f::Constant(0.5f));
    auto [it, added] = pick.emplace(key, i);
    if (!added && (body.vertices[i] - centre).squaredNorm() < (body.vertices[it->second] - centre).squaredNorm()) {
      it->second = i;
    }
  }
  for (const auto& [key, i] : pick) {
    nodes_.push_back(body.vertices[i]);
    nodeJoints_.push_back(dominantJoint(skin[i]));
  }
  translations_.assign(nodes_.size(), Eigen::Vector3f::Zero());

  // The look-up grid: cells of 2 s, so the nodes within 2 s of a point lie in its 3x3x3 cells.
  const float cell = 2.0f * s;
  gridLo_ = lo - Eigen::Vector3f::Constant(cell);
  for (int c = 0; c < 3; ++c) gridDims_[c] = static_cast<int>(std::floor((hi[c] - gridLo_[c]) / cell)) + 2;
  gridStart_.assign(static_cast<std::size_t>(gridDims_[0]) * gridDims_[1] * gridDims_[2] + 1, 0);
  auto cellIndex = [&](const Eigen::Vector3f& p) {
    std::array<int, 3> c;
    for (int k = 0; k < 3; ++k) c[k] = std::clamp(static_cast<int>(std::floor((p[k] - gridLo_[k]) / cell)), 0, gridDims_[k] - 1);
    return (static_cast<std::size_t>(c[2]) * gridDims_[1] + c[1]) * gridDims_[0] + c[0];
  };
  for (const Eigen::Vector3f& g : nodes_) ++gridStart_[cellIndex(g) + 1];
  for (std::size_t k = 1; k < gridStart_.size(); ++k) gridStart_[k] += gridStart_[k - 1];
  gridItems_.resize(nodes_.size());
  {
    std::vector<int> fill(gridStart_.begin(), gridStart_.end() - 1);
    for (int j = 0; j < nodeCount(); ++j) gridItems_[fill[cellIndex(nodes_[j])]++] = j;
  }

  // Smoothness edges: each node to its graphNeighbours nearest compatible nodes within 2 s.
  std::vector<std::pair<int, int>> edges;
  for (int j = 0; j < nodeCount(); ++j) {
    std::vector<std::pair<float, int>> candidates;
    const float r2 = 4.0f * s * s;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Eigen::Vector3f p = nodes_[j] + cell * Eigen::Vector3f(dx, dy, dz);
          const std::size_t k = cellIndex(p);
          for (int e = gridStart_[k]; e < gridStart_[k + 1]; ++e) {
            const int other = gridItems_[e];
            if (other == j || !compatible(nodeJoints_[other], nodeJoints_[j])) continue;
            const float d = (nodes_[other] - nodes_[j]).squaredNorm();
            if (d <= r2) candidates.emplace_back(d, other);
          }
        }
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    for (int c = 0; c < std::min<int>(params.graphNeighbours, static_cast<int>(candidates.size())); ++c) {
      edges.emplace_back(std::min(j, candidates[c].second), std::max(j, candidates[c].second));
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  edges_ = std::move(edges);
  // Per node, its edge neighbours (CSR): the smoothness term's Laplacian.
  adjStart_.assign(nodes_.size() + 1, 0);
  adj_.resize(2 * edges_.size());
  for (const auto& [j, k] : edges_) ++adjStart_[j + 1], ++adjStart_[k + 1];
  for (std::size_t j = 0; j < nodes_.size(); ++j) adjStart_[j + 1] += adjStart_[j];
  std::vector<int> fill(adjStart_.begin(), adjStart_.end() - 1);
  for (const auto& [j, k] : edges_) adj_[fill[j]++] = k, adj_[fill[k]++] = j;
}

std::vector<NodeBinding> EmbeddedDeformation::bind(const std::vector<Eigen::Vector3f>& points,
                                                   const std::vector<PointSkin>& skins) const {
  if (points.size() != skins.size()) throw std::invalid_argument("EmbeddedDeformation::bind: one skin per point");
  const float s = static_cast<float>(params_.nodeSpacingM), cell = 2.0f * s, r2 = 4.0f * s * s;
  const int K = params_.nodesPerPoint;
  std::vector<NodeBinding> out(points.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const Eigen::Vector3f& x = points[i];
      const int joint = dominantJoint(skins[i]);
      std::array<std::pair<float, int>, 4> best;
      best.fill({std::numeric_limits<float>::infinity(), -1});
      std::array<int, 3> c;
      for (int k = 0; k < 3; ++k) c[k] = static_cast<int>(std::floor((x[k] - gridLo_[k]) / cell));
      for (int z = std::max(c[2] - 1, 0); z <= std::min(c[2] + 1, gridDims_[2] - 1); ++z)
        for (int y = std::max(c[1] - 1, 0); y <= std::min(c[1] + 1, gridDims_[1] - 1); ++y)
          for (int xx = std::max(c[0] - 1, 0); xx <= std::min(c[0] + 1, gridDims_[0] - 1); ++xx) {
            const std::size_t k = (static_cast<std::size_t>(z) * gridDims_[1] + y) * gridDims_[0] + xx;
            for (int e = gridStart_[k]; e < gridStart_[k + 1]; ++e) {
              const int j = gridItems_[e];
              if (!compatible(nodeJoints_[j], joint)) continue;
              const float d = (nodes_[j] - x).squaredNorm();
              if (d > r2) continue;
              // Insert into the K nearest (ties: the lower node index).
              std::pair<float, int> cand{d, j};
              for (int q = 0; q < K; ++q) {
                if (cand < best[q]) std::swap(cand, best[q]);
              }
            }
          }
      float sum = 0.0f;
      NodeBinding& b = out[i];
      for (int q = 0; q < K; ++q) {
        if (best[q].second < 0) break;
        b.nodes[q] = best[q].second;
        b.weights[q] = std::exp(-best[q].first / (2.0f * s * s));
        sum += b.weights[q];
      }
      if (sum > 0.0f) {
        for (float& w : b.weights) w /= sum;
      }
    }
  });
  return out;
}

Eigen::Vector3f EmbeddedDeformation::displacement(const NodeBinding& b) const {
  Eigen::Vector3f d = Eigen::Vector3f::Zero();
  for (int q = 0; q < 4; ++q) {
    if (b.nodes[q] >= 0) d += b.weights[q] * translations_[b.nodes[q]];
  }
  return d;
}

std::vector<Eigen::Vector3f> EmbeddedDeformation::displacements(const std::vector<NodeBinding>& bindings) const {
  std::vector<Eigen::Vector3f> out(bindings.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, bindings.size(), 8192), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) out[i] = displacement(bindings[i]);
  });
  return out;
}

void EmbeddedDeformation::setTranslations(const std::vector<Eigen::Vector3f>& t) {
  if (t.size() != nodes_.size()) throw std::invalid_argument("EmbeddedDeformation::setTranslations: one per node");
  translations_ = t;
}

DeformationFitStats EmbeddedDeformation::fit(const std::vector<Eigen::Vector3f>& points,
                                             const std::vector<Eigen::Vector3f>& normals,
                                             const std::vector<PointSkin>& skins,
                                             const std::vector<NodeBinding>& bindings,
                                             const std::vector<Eigen::Matrix<double, 3, 4>>& warps,
                                             const cv::Mat& depth, const cv::Mat& depthNormals,
                                             const PinholeCamera& camera, const std::vector<float>* skinShare) {
  const std::size_t n = points.size();
  if (normals.size() != n || skins.size() != n || bindings.size() != n) {
    throw std::invalid_argument("EmbeddedDeformation::fit: points, normals, skins and bindings differ in size");
  }
  if (depth.type() != CV_32FC1 || depth.cols != camera.width || depth.rows != camera.height ||
      depthNormals.type() != CV_32FC3 || depthNormals.size() != depth.size()) {
    throw std::invalid_argument("EmbeddedDeformation::fit: depth (CV_32FC1) and normals (CV_32FC3) of the camera's size");
  }
  std::vector<Eigen::Matrix<double, 3, 4>> M(256, Eigen::Matrix<double, 3, 4>::Zero());
  std::copy(warps.begin(), warps.begin() + std::min<std::size_t>(warps.size(), 256), M.begin());
  const int N = nodeCount();
  DeformationFitStats stats;
  stats.points = static_cast<int>(n);
  const NodePoints byNode = transposeBindings(bindings, N);
  std::vector<Eigen::Matrix<double, 3, 4>> A(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) { A[i] = blend(skins[i], M); });
  const std::vector<Eigen::Vector3f> previous = translations_;

  // Per pair: the residual's row a = R^T n_u (d r / d t_j = w_j a), the residual and the
  // Huber weight; w = 0 marks a point without a pair.
  std::vector<Eigen::Vector3d> rowA(n);
  std::vector<double> resid(n), weight(n);
  auto pairUp = [&]() {
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
      weight[i] = 0.0;
      const Eigen::Vector3d x = points[i].cast<double>() + displacement(bindings[i]).cast<double>();
      const Eigen::Vector3d xt = A[i].leftCols<3>() * x + A[i].col(3);
      if (!(xt.z() > 1e-6)) return;
      const int u = static_cast<int>(std::lround(camera.fx * xt.x() / xt.z() + camera.cx));
      const int v = static_cast<int>(std::lround(camera.fy * xt.y() / xt.z() + camera.cy));
      if (u < 0 || v < 0 || u >= camera.width || v >= camera.height) return;
      const float d = depth.at<float>(v, u);
      if (!(d > 0.0f)) return;
      const cv::Vec3f nc = depthNormals.at<cv::Vec3f>(v, u);
      const Eigen::Vector3d nu(nc[0], nc[1], nc[2]);
      if (!(nu.squaredNorm() > 0.5)) return;
      const Eigen::Vector3d q((u - camera.cx) * d / camera.fx, (v - camera.cy) * d / camera.fy, d);
      if ((xt - q).norm() > params_.maxDistanceM) return;
      const Eigen::Vector3d np = (A[i].leftCols<3>() * normals[i].cast<double>()).normalized();
      if (np.dot(nu) < params_.minNormalCos || np.dot(-xt) <= 0.0) return;  // another surface, or facing away
      const double e = nu.dot(xt - q);
      const double a = std::abs(e);
      weight[i] = a <= params_.robustScaleM ? 1.0 : params_.robustScaleM / a;
      resid[i] = e;
      rowA[i] = A[i].leftCols<3>().transpose() * nu;
    });
  };
  auto rms = [&]() {
    double s = 0;
    int c = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (weight[i] > 0) s += resid[i] * resid[i], ++c;
    return std::make_pair(c > 0 ? std::sqrt(s / c) : 0.0, c);
  };
  const std::vector<int>& adjStart = adjStart_;
  const std::vector<int>& adj = adj_;
  const double ls = params_.lambdaSmooth, lt = params_.lambdaTemporal;
  // The zero term per node: lambda_zero, plus lambda_skin times the node's skin share (bare
  // skin moves with the skinning; only the clothes move on the body).
  std::vector<double> zero(static_cast<std::size_t>(N), params_.lambdaZero);
  if (skinShare) {
    if (skinShare->size() != n) throw std::invalid_argument("EmbeddedDeformation::fit: one skin share per point");
    for (int j = 0; j < N; ++j) {
      double s = 0, w = 0;
      for (int e = byNode.start[j]; e < byNode.start[j + 1]; ++e) {
        s += byNode.weight[e] * (*skinShare)[byNode.point[e]];
        w += byNode.weight[e];
      }
      if (w > 0) zero[j] += params_.lambdaSkin * s / w;
    }
  }
  using Vec = std::vector<Eigen::Vector3d>;
  // y = H v: data J^T W J v + smoothness Laplacian + (lt + l0) v. Gathered per node in
  // its point order: deterministic for any thread count.
  std::vector<double> pointDot(n);
  auto applyH = [&](const Vec& v, Vec& y) {
    tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
      double s = 0;
      if (weight[i] > 0) {
        for (int q = 0; q < 4; ++q)
          if (const int j = bindings[i].nodes[q]; j >= 0) s += bindings[i].weights[q] * rowA[i].dot(v[j]);
      }
      pointDot[i] = weight[i] * s;
    });
    tbb::parallel_for(0, N, [&](int j) {
      Eigen::Vector3d acc = (lt + zero[j]) * v[j];
      for (int e = byNode.start[j]; e < byNode.start[j + 1]; ++e) {
        const int i = byNode.point[e];
        if (weight[i] > 0) acc += byNode.weight[e] * pointDot[i] * rowA[i];
      }
      for (int e = adjStart[j]; e < adjStart[j + 1]; ++e) acc += ls * (v[j] - v[adj[e]]);
      y[j] = acc;
    });
  };

  for (int it = 0; it < params_.iterations; ++it) {
    pairUp();
    const auto [r0, pairs] = rms();
    if (it == 0) stats.rmsBeforeM = r0;
    stats.pairs = pairs;
    // Gradient g = J^T W r + smoothness + temporal + zero terms at the current t; the step
    // solves H delta = -g.
    Vec g(N), diag3(N);
    std::vector<Eigen::Matrix3d> precond(N);
    tbb::parallel_for(0, N, [&](int j) {
      const Eigen::Vector3d t = translations_[j].cast<double>();
      Eigen::Vector3d acc = lt * (t - previous[j].cast<double>()) + zero[j] * t;
      Eigen::Matrix3d P = (lt + zero[j]) * Eigen::Matrix3d::Identity();
      for (int e = byNode.start[j]; e < byNode.start[j + 1]; ++e) {
        const int i = byNode.point[e];
        if (weight[i] <= 0) continue;
        const double a = byNode.weight[e];
        acc += a * weight[i] * resid[i] * rowA[i];
        P += a * a * weight[i] * rowA[i] * rowA[i].transpose();
      }
      for (int e = adjStart[j]; e < adjStart[j + 1]; ++e) {
        acc += ls * (t - translations_[adj[e]].cast<double>());
        P += ls * Eigen::Matrix3d::Identity();
      }
      g[j] = -acc;  // the right-hand side
      precond[j] = P.inverse();
    });
    // Preconditioned conjugate gradients from delta = 0.
    Vec x(N, Eigen::Vector3d::Zero()), r = g, z(N), p(N), Ap(N);
    auto dot = [&](const Vec& a, const Vec& b) {
      double s = 0;
      for (int j = 0; j < N; ++j) s += a[j].dot(b[j]);
      return s;
    };
    for (int j = 0; j < N; ++j) z[j] = precond[j] * r[j];
    p = z;
    double rz = dot(r, z);
    const double stop = params_.cgTolerance * params_.cgTolerance * dot(g, g);
    for (int k = 0; k < params_.maxCgIterations && dot(r, r) > stop; ++k) {
      applyH(p, Ap);
      const double alpha = rz / dot(p, Ap);
      for (int j = 0; j < N; ++j) x[j] += alpha * p[j], r[j] -= alpha * Ap[j];
      for (int j = 0; j < N; ++j) z[j] = precond[j] * r[j];
      const double rzNext = dot(r, z);
      const double beta = rzNext / rz;
      rz = rzNext;
      for (int j = 0; j < N; ++j) p[j] = z[j] + beta * p[j];
      ++stats.cgIterations;
    }
    for (int j = 0; j < N; ++j) translations_[j] += x[j].cast<float>();
  }
  if (params_.iterations > 0) {
    pairUp();
    std::tie(stats.rmsAfterM, stats.pairs) = rms();
  }
  for (const Eigen::Vector3f& t : translations_) stats.maxTranslationM = std::max<double>(stats.maxTranslationM, t.norm());
  return stats;
}

DeformationFitStats EmbeddedDeformation::fitToSurface(const CanonicalTsdf& tsdf, const std::vector<NodeBinding>& voxelBindings,
                                                      const std::vector<Eigen::Matrix<double, 3, 4>>& warps,
                                                      const cv::Mat& depth, const cv::Mat& depthNormals,
                                                      const PinholeCamera& camera) {
  if (voxelBindings.size() != static_cast<std::size_t>(tsdf.voxelCount())) {
    throw std::invalid_argument("EmbeddedDeformation::fitToSurface: one binding per band voxel");
  }
  const std::vector<int> surface =
      tsdf.surfaceVoxels(static_cast<float>(params_.surfaceBandVoxels * tsdf.params().voxelM),
                         static_cast<float>(params_.surfaceMinWeight));
  if (surface.empty()) return {};  // nothing fused yet: the first frame is the canonical state
  const std::size_t n = surface.size();
  std::vector<Eigen::Vector3f> points(n), normals(n);
  std::vector<PointSkin> skins(n);
  std::vector<NodeBinding> bindings(n);
  std::vector<float> skinShare(n, 0.0f);
  for (std::size_t k = 0; k < n; ++k) {
    const int i = surface[k];
    points[k] = tsdf.surfacePoint(i);
    normals[k] = tsdf.normal(i);
    skins[k] = tsdf.skins()[i];
    bindings[k] = voxelBindings[i];
    const float votes = tsdf.labelFrequency(i, 1) + tsdf.labelFrequency(i, 2) + tsdf.labelFrequency(i, 3);
    if (votes > 0.0f) skinShare[k] = tsdf.labelFrequency(i, 3) / votes;
  }
  return fit(points, normals, skins, bindings, warps, depth, depthNormals, camera, &skinShare);
}

}  // namespace simulcap
