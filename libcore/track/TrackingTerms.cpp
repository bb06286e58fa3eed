#include "track/TrackingTerms.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

namespace simulcap {

namespace {

constexpr int kT = 3 * kJointCount;  ///< column of the translation

/// @brief The non-zero entries of point @p i's row along @p a: (column, value) pairs.
int rowEntries(const SkinInfluences& inf, const SkinningResults& res, int i,
               const Eigen::Vector3d& a, int* cols, double* vals) {
  int n = 0;
  for (int e = inf.chainOffsets[i]; e < inf.chainOffsets[i + 1]; ++e) {
    const int k = inf.chainJoints[e];
    const Eigen::Vector3d c = res.lever(e).cross(a);  // d (a . v) / d delta_k = r x a
    for (int j = 0; j < 3; ++j) cols[n] = 3 * k + j, vals[n++] = c[j];
  }
  for (int j = 0; j < 3; ++j) cols[n] = kT + j, vals[n++] = a[j];
  return n;
}

/// @brief The camera-frame point of world point @p p.
Eigen::Vector3d toCamera(const DepthObservation& obs, const Eigen::Vector3d& p) {
  return obs.worldToMain.topLeftCorner<3, 3>() * p + obs.worldToMain.topRightCorner<3, 1>();
}

/// @brief Pixel index of camera point @p c, or -1 outside the image or behind the camera.
long pixelOf(const DepthObservation& obs, const Eigen::Vector3d& c, int* uOut = nullptr,
             int* vOut = nullptr) {
  if (!(c.z() > 1e-6)) return -1;
  const int u = static_cast<int>(std::lround(obs.camera.fx * c.x() / c.z() + obs.camera.cx));
  const int v = static_cast<int>(std::lround(obs.camera.fy * c.y() / c.z() + obs.camera.cy));
  if (u < 0 || v < 0 || u >= obs.camera.width || v >= obs.camera.height) return -1;
  if (uOut) *uOut = u, *vOut = v;
  return static_cast<long>(v) * obs.camera.width + u;
}

}  // namespace

void PoseNormalEquations::setZero() {
  H.setZero();
  g.setZero();
}

void PoseNormalEquations::addPointRow(const SkinInfluences& inf, const SkinningResults& res, int i,
                                      const Eigen::Vector3d& a, double e, double w) {
  int cols[3 * kJointCount + 3];
  double vals[3 * kJointCount + 3];
  const int n = rowEntries(inf, res, i, a, cols, vals);
  for (int p = 0; p < n; ++p) {
    const double wv = w * vals[p];
    g[cols[p]] += wv * e;
    for (int q = p; q < n; ++q) H(cols[p], cols[q]) += wv * vals[q];  // upper part, see solve
  }
}

void PoseNormalEquations::addPointVector(const SkinInfluences& inf, const SkinningResults& res,
                                         int i, const Eigen::Vector3d& e, double w) {
  for (int c = 0; c < 3; ++c) addPointRow(inf, res, i, Eigen::Vector3d::Unit(c), e[c], w);
}

void PoseNormalEquations::addDense(const Eigen::VectorXd& r, const Eigen::MatrixXd& J, double w) {
  const PoseMatrix JtJ = w * (J.transpose() * J);
  H += JtJ.triangularView<Eigen::Upper>().toDenseMatrix();
  g += w * (J.transpose() * r);
}

PoseVector PoseNormalEquations::solve(double damping, const std::vector<int>& frozenJoints) const {
  PoseMatrix A = H.selfadjointView<Eigen::Upper>();
  PoseVector b = -g;
  for (int i = 0; i < kPoseDofs; ++i) A(i, i) += damping * A(i, i) + 1e-12;
  for (int k : frozenJoints) {
    for (int j = 0; j < 3; ++j) {
      const int c = 3 * k + j;
      A.row(c).setZero();
      A.col(c).setZero();
      A(c, c) = 1.0;
      b[c] = 0.0;
    }
  }
  return A.ldlt().solve(b);
}

PoseVector pointRow(const SkinInfluences& inf, const SkinningResults& res, int i,
                    const Eigen::Vector3d& a) {
  int cols[3 * kJointCount + 3];
  double vals[3 * kJointCount + 3];
  const int n = rowEntries(inf, res, i, a, cols, vals);
  PoseVector row = PoseVector::Zero();
  for (int p = 0; p < n; ++p) row[cols[p]] += vals[p];
  return row;
}

std::vector<DataPair> findDataPairs(const DepthObservation& obs, const std::vector<double>& vertices,
                                    const std::vector<double>& normals,
                                    const std::vector<float>& zbuffer, const PairGates& gates) {
  std::vector<DataPair> pairs;
  const int n = static_cast<int>(vertices.size() / 3);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d v(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
    const Eigen::Vector3d c = toCamera(obs, v);
    const long px = pixelOf(obs, c);
    if (px < 0 || !obs.valid(px) || !(zbuffer[px] > 0.0f)) continue;
    if (std::abs(c.z() - zbuffer[px]) > gates.visibilityToleranceM) continue;  // hidden
    const Eigen::Vector3d u = obs.points[px].cast<double>(), nu = obs.normals[px].cast<double>();
    if ((v - u).norm() > gates.maxDistanceM) continue;
    const Eigen::Vector3d nv(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
    if (nv.dot(nu) < gates.minNormalCos) continue;
    pairs.push_back({i, u, nu});
  }
  return pairs;
}

std::vector<DataPair> findDepthToModelPairs(const DepthObservation& obs,
                                            const std::vector<double>& vertices,
                                            const std::vector<double>& normals,
                                            const PairGates& gates, int step) {
  const double h = gates.maxDistanceM;
  const Eigen::Vector3d eye = obs.cameraCentre();
  auto cellOf = [h](const Eigen::Vector3d& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / h)), static_cast<int>(std::floor(p.y() / h)),
                           static_cast<int>(std::floor(p.z() / h)));
  };
  auto key = [](const Eigen::Vector3i& c) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.x()) & 0x1fffff) << 42) |
           (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.y()) & 0x1fffff) << 21) |
           (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.z()) & 0x1fffff));
  };
  // Front-facing vertices, bucketed (sorted by cell key: one flat array, no hashing).
  const int n = static_cast<int>(vertices.size() / 3);
  std::vector<std::pair<std::uint64_t, int>> cells;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d v(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
    const Eigen::Vector3d nv(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
    if (nv.dot(eye - v) > 0) cells.emplace_back(key(cellOf(v)), i);
  }
  std::sort(cells.begin(), cells.end());
  std::vector<DataPair> pairs;
  const int w = obs.camera.width, hgt = obs.camera.height;
  for (int pv = 0; pv < hgt; pv += step)
    for (int pu = 0; pu < w; pu += step) {
      const std::size_t px = static_cast<std::size_t>(pv) * w + pu;
      if (!obs.valid(px)) continue;
      const Eigen::Vector3d u = obs.points[px].cast<double>(), nu = obs.normals[px].cast<double>();
      const Eigen::Vector3i c = cellOf(u);
      int best = -1;
      double bestD = h * h;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const std::uint64_t k = key(c + Eigen::Vector3i(dx, dy, dz));
            auto it = std::lower_bound(cells.begin(), cells.end(), std::make_pair(k, -1));
            for (; it != cells.end() && it->first == k; ++it) {
              const int i = it->second;
              const Eigen::Vector3d v(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
              const double d = (v - u).squaredNorm();
              if (d >= bestD) continue;
              const Eigen::Vector3d nv(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
              if (nv.dot(nu) < gates.minNormalCos) continue;
              best = i, bestD = d;
            }
          }
      if (best >= 0) pairs.push_back({best, u, nu});
    }
  return pairs;
}

std::vector<BehindPair> findBehindPairs(const DepthObservation& obs,
                                        const std::vector<double>& vertices,
                                        const PairGates& gates) {
  std::vector<BehindPair> pairs;
  const int n = static_cast<int>(vertices.size() / 3), r = gates.behindSearchPx;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d v(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
    const Eigen::Vector3d c = toCamera(obs, v);
    int u0 = 0, v0 = 0;
    const long px = pixelOf(obs, c, &u0, &v0);
    if (px < 0 || !obs.valid(px)) continue;
    if (!(c.z() < toCamera(obs, obs.smoothPoints[px].cast<double>()).z() - gates.behindMarginM)) continue;
    long best = -1;
    double bestD = 0;
    for (int dv = -r; dv <= r; ++dv)
      for (int du = -r; du <= r; ++du) {
        const int uu = u0 + du, vv = v0 + dv;
        if (uu < 0 || vv < 0 || uu >= obs.camera.width || vv >= obs.camera.height) continue;
        const long q = static_cast<long>(vv) * obs.camera.width + uu;
        if (!obs.valid(q)) continue;
        const double d = (obs.smoothPoints[q].cast<double>() - v).squaredNorm();
        if (best < 0 || d < bestD) best = q, bestD = d;
      }
    // In front of the observed surface at u (along its normal, which faces the camera),
    // not merely of the depth at its own pixel: a vertex on a limb's rim may round onto the
    // pixel of the part behind it.
    const Eigen::Vector3d u = obs.smoothPoints[best].cast<double>(), nu = obs.normals[best].cast<double>();
    if (!(nu.dot(v - u) > gates.behindMarginM)) continue;
    pairs.push_back({i, u - nu * gates.behindSigmaM});
  }
  return pairs;
}

double huber(double e, double scale, double* weight) {
  const double a = std::abs(e);
  if (a <= scale) {
    if (weight) *weight = 1.0;
    return e * e;
  }
  if (weight) *weight = scale / a;
  return 2.0 * scale * a - scale * scale;
}

void posePriorRows(const PosePrior& prior, const PoseLinearization& lin, int component,
                   Eigen::VectorXd& r, Eigen::MatrixXd& J) {
  const std::vector<int>& joints = prior.joints();
  const int d = prior.dimension();
  Eigen::VectorXd theta(d);
  for (std::size_t j = 0; j < joints.size(); ++j) theta.segment<3>(3 * j) = lin.pose.rotations[joints[j]];
  r.resize(d + 1);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Jt(d + 1, d);
  prior.residual(theta.data(), r.data(), Jt.data(), component);
  J.setZero(d + 1, kPoseDofs);
  for (std::size_t j = 0; j < joints.size(); ++j) {
    Eigen::Matrix3d chain;
    lin.jointRotation(joints[j], Eigen::Vector3d::Zero(), &chain);
    J.middleCols<3>(3 * joints[j]) = Jt.middleCols<3>(3 * j) * chain;
  }
}

}  // namespace simulcap
