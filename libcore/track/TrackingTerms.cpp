#include "track/TrackingTerms.h"

#include <Eigen/Cholesky>
#include <tbb/parallel_for.h>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <utility>

namespace simulcap {

namespace {

constexpr int kT = 3 * kJointCount;  ///< column of the translation

/// @brief Runs @p fill(begin, end, out) over fixed blocks of [0, n) in parallel (TBB) and
/// concatenates the blocks' outputs in block order: the result does not depend on the
/// thread count.
template <class Pair, class Fill>
std::vector<Pair> gatherBlocks(int n, int block, const Fill& fill) {
  const int blocks = (n + block - 1) / block;
  std::vector<std::vector<Pair>> parts(static_cast<std::size_t>(std::max(blocks, 0)));
  tbb::parallel_for(0, blocks, [&](int b) {
    fill(b * block, std::min(n, (b + 1) * block), parts[b]);
  });
  std::size_t total = 0;
  for (const auto& p : parts) total += p.size();
  std::vector<Pair> out;
  out.reserve(total);
  for (auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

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

ChainGroups ChainGroups::of(const SkinInfluences& inf) {
  ChainGroups groups;
  std::map<std::vector<int>, int> index;
  const int n = static_cast<int>(inf.chainOffsets.size()) - 1;
  groups.groupOfPoint.resize(static_cast<std::size_t>(std::max(n, 0)));
  for (int i = 0; i < n; ++i) {
    std::vector<int> cols;
    for (int e = inf.chainOffsets[i]; e < inf.chainOffsets[i + 1]; ++e)
      for (int j = 0; j < 3; ++j) cols.push_back(3 * inf.chainJoints[e] + j);
    for (int j = 0; j < 3; ++j) cols.push_back(kT + j);
    const auto [it, added] = index.emplace(cols, static_cast<int>(groups.columns.size()));
    if (added) groups.columns.push_back(cols);
    groups.groupOfPoint[i] = it->second;
  }
  return groups;
}

void PoseNormalEquations::addPointRows(const SkinInfluences& inf, const SkinningResults& res,
                                       const ChainGroups& groups, const std::vector<PointRow>& rows) {
  const int G = static_cast<int>(groups.columns.size());
  std::vector<int> begin(static_cast<std::size_t>(G) + 1, 0), order(rows.size());
  for (const PointRow& r : rows) ++begin[groups.groupOfPoint[r.vertex] + 1];
  for (int k = 0; k < G; ++k) begin[k + 1] += begin[k];
  {
    std::vector<int> fill(begin.begin(), begin.end() - 1);
    for (std::size_t r = 0; r < rows.size(); ++r) order[fill[groups.groupOfPoint[rows[r].vertex]]++] = static_cast<int>(r);
  }
  std::vector<Eigen::MatrixXd> blockH(static_cast<std::size_t>(G));
  std::vector<Eigen::VectorXd> blockG(static_cast<std::size_t>(G));
  tbb::parallel_for(0, G, [&](int k) {
    const int m = begin[k + 1] - begin[k];
    if (m == 0) return;
    const int n = static_cast<int>(groups.columns[k].size());
    Eigen::MatrixXd J(m, n);
    Eigen::VectorXd r(m);
    int cols[3 * kJointCount + 3];
    double vals[3 * kJointCount + 3];
    for (int s = 0; s < m; ++s) {
      const PointRow& row = rows[order[begin[k] + s]];
      rowEntries(inf, res, row.vertex, row.a, cols, vals);
      const double sw = std::sqrt(row.w);
      for (int c = 0; c < n; ++c) J(s, c) = sw * vals[c];
      r[s] = sw * row.e;
    }
    blockH[k].noalias() = J.transpose() * J;
    blockG[k].noalias() = J.transpose() * r;
  });
  for (int k = 0; k < G; ++k) {
    if (blockH[k].size() == 0) continue;
    const std::vector<int>& cols = groups.columns[k];
    const int n = static_cast<int>(cols.size());
    for (int p = 0; p < n; ++p) {
      g[cols[p]] += blockG[k][p];
      for (int q = p; q < n; ++q) H(cols[p], cols[q]) += blockH[k](p, q);  // upper part
    }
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
                                    const std::vector<float>& zbuffer, const PairGates& gates,
                                    int* visible) {
  const int n = static_cast<int>(vertices.size() / 3);
  std::atomic<int> shown{0};
  std::vector<DataPair> pairs = gatherBlocks<DataPair>(n, 1024, [&](int begin, int end, std::vector<DataPair>& pairs) {
    int count = 0;
    for (int i = begin; i < end; ++i) {
      const Eigen::Vector3d v(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
      const Eigen::Vector3d c = toCamera(obs, v);
      const long px = pixelOf(obs, c);
      if (px < 0 || !(zbuffer[px] > 0.0f)) continue;
      if (std::abs(c.z() - zbuffer[px]) > gates.visibilityToleranceM) continue;  // hidden
      ++count;
      if (!obs.valid(px)) continue;
      const Eigen::Vector3d u = obs.points[px].cast<double>(), nu = obs.normals[px].cast<double>();
      if ((v - u).norm() > gates.maxDistanceM) continue;
      const Eigen::Vector3d nv(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
      if (nv.dot(nu) < gates.minNormalCos) continue;
      if (nu.dot(v - u) < -gates.occludedM) continue;  // behind the surface: hidden by it
      pairs.push_back({i, u, nu});
    }
    shown += count;
  });
  if (visible) *visible = shown;
  return pairs;
}

namespace {

/// @brief Front-facing vertices bucketed in a dense uniform grid (counting sort into CSR,
/// each cell's positions and normals copied next to each other), queried ring by ring
/// outwards until no nearer vertex can exist. Hand-written for speed: one query per depth
/// pixel (~5k per ICP iteration) must cost a few cells, not a tree walk with allocation.
class VertexGrid {
 public:
  VertexGrid(const std::vector<double>& vertices, const std::vector<double>& normals,
             const std::vector<int>& ids, double cell)
      : cell_(cell) {
    const auto at = [&](int i) {
      return Eigen::Vector3d(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
    };
    lo_ = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo_;
    for (int i : ids) {
      lo_ = lo_.cwiseMin(at(i));
      hi = hi.cwiseMax(at(i));
    }
    if (ids.empty()) return;
    for (int c = 0; c < 3; ++c) dims_[c] = static_cast<int>(std::floor((hi[c] - lo_[c]) / cell)) + 1;
    start_.assign(static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2] + 1, 0);
    for (int i : ids) ++start_[index(cellOf(at(i))) + 1];
    for (std::size_t k = 1; k < start_.size(); ++k) start_[k] += start_[k - 1];
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    items_.resize(ids.size());
    for (int i : ids) {  // stable: ids in their order within a cell
      Item& it = items_[fill[index(cellOf(at(i)))]++];
      it.id = i;
      for (int c = 0; c < 3; ++c) it.p[c] = vertices[3 * i + c], it.n[c] = normals[3 * i + c];
    }
  }

  /// @brief The items of one cell's 3x3x3 neighbourhood in ring order (the cell, then
  /// ring 1 in z, y, x order), reused by the next query in the same cell: neighbouring
  /// depth pixels mostly share a cell, so the 27 cell look-ups are paid once per run.
  struct Neighbourhood {
    Eigen::Vector3i cell{-1, -1, -1};
    std::vector<int> ring0, ring1;  ///< item indices
  };

  /// @brief The permutation of the @p count points @p point(k) that sorts them by grid
  /// cell (stable; points outside the grid last).
  template <class Point>
  std::vector<int> cellOrder(std::size_t count, const Point& point) const {
    const std::size_t cells = start_.empty() ? 0 : start_.size() - 1;
    std::vector<std::size_t> key(count);
    std::vector<int> begin(cells + 2, 0);
    for (std::size_t k = 0; k < count; ++k) {
      const Eigen::Vector3i c = cellOf(point(k));
      const bool inside = (c.array() >= 0).all() && c.x() < dims_[0] && c.y() < dims_[1] && c.z() < dims_[2];
      key[k] = inside ? index(c) : cells;
      ++begin[key[k] + 1];
    }
    for (std::size_t c = 1; c < begin.size(); ++c) begin[c] += begin[c - 1];
    std::vector<int> order(count);
    for (std::size_t k = 0; k < count; ++k) order[begin[key[k]]++] = static_cast<int>(k);
    return order;
  }

  /// @brief The nearest vertex to @p q within @p radius whose normal has at least
  /// @p minCos with @p nq, or -1 (the first of equals in ring, then cell order).
  int nearest(const Eigen::Vector3d& q, const Eigen::Vector3d& nq, double radius, double minCos,
              Neighbourhood& near) const {
    if (items_.empty()) return -1;
    const Eigen::Vector3i c = cellOf(q);
    // Distance from q to its own cell's faces: ring r's cells lie at least
    // (r - 1) cell + margin away (the margin is 0 for a q outside the grid).
    double margin = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
      const double f = q[k] - lo_[k] - c[k] * cell_;
      margin = std::min({margin, f, cell_ - f});
    }
    margin = std::max(margin, 0.0);
    if (near.cell != c) {
      near.cell = c;
      near.ring0.clear(), near.ring1.clear();
      forShell(c, 0, [&](std::size_t k) { for (int s = start_[k]; s < start_[k + 1]; ++s) near.ring0.push_back(s); });
      forShell(c, 1, [&](std::size_t k) { for (int s = start_[k]; s < start_[k + 1]; ++s) near.ring1.push_back(s); });
    }
    const int rings = static_cast<int>(std::ceil(radius / cell_));
    int best = -1;
    double bestD = radius * radius;
    const auto test = [&](int s) {
      const Item& it = items_[s];
      const double dx = it.p[0] - q.x(), dy = it.p[1] - q.y(), dz = it.p[2] - q.z();
      const double d = dx * dx + dy * dy + dz * dz;
      if (d < bestD && it.n[0] * nq.x() + it.n[1] * nq.y() + it.n[2] * nq.z() >= minCos)
        best = it.id, bestD = d;
    };
    for (int s : near.ring0) test(s);
    for (int r = 1; r <= rings; ++r) {
      const double reach = (r - 1) * cell_ + margin;
      if (reach * reach >= bestD) break;  // no vertex of ring r or beyond is nearer
      if (r == 1) {
        for (int s : near.ring1) test(s);
      } else {
        forShell(c, r, [&](std::size_t k) { for (int s = start_[k]; s < start_[k + 1]; ++s) test(s); });
      }
    }
    return best;
  }

 private:
  struct Item {
    double p[3], n[3];
    int id;
  };
  /// @brief Calls @p visit(cell index) for the grid cells at Chebyshev distance @p r from
  /// @p c, in z, y, x order.
  template <class Visit>
  void forShell(const Eigen::Vector3i& c, int r, const Visit& visit) const {
    for (int z = std::max(c.z() - r, 0); z <= std::min(c.z() + r, dims_[2] - 1); ++z)
      for (int y = std::max(c.y() - r, 0); y <= std::min(c.y() + r, dims_[1] - 1); ++y) {
        // On the shell only: the whole x range on its z and y faces, else its two ends.
        const bool face = std::abs(z - c.z()) == r || std::abs(y - c.y()) == r;
        const int xs[2] = {c.x() - r, c.x() + r};
        const int x0 = std::max(c.x() - r, 0), x1 = std::min(c.x() + r, dims_[0] - 1);
        const int count = face ? x1 - x0 + 1 : (r == 0 ? 1 : 2);
        for (int j = 0; j < count; ++j) {
          const int x = face ? x0 + j : xs[j];
          if (x < 0 || x >= dims_[0]) continue;
          visit(index(Eigen::Vector3i(x, y, z)));
        }
      }
  }
  Eigen::Vector3i cellOf(const Eigen::Vector3d& p) const {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k) c[k] = static_cast<int>(std::floor((p[k] - lo_[k]) / cell_));
    return c;
  }
  std::size_t index(const Eigen::Vector3i& c) const {
    return (static_cast<std::size_t>(c.z()) * dims_[1] + c.y()) * dims_[0] + c.x();
  }

  double cell_;
  Eigen::Vector3d lo_;
  int dims_[3] = {0, 0, 0};
  std::vector<int> start_;
  std::vector<Item> items_;
};

}  // namespace

std::vector<DataPair> findDepthToModelPairs(const DepthObservation& obs,
                                            const std::vector<double>& vertices,
                                            const std::vector<double>& normals,
                                            const PairGates& gates, int step) {
  const Eigen::Vector3d eye = obs.cameraCentre();
  const int n = static_cast<int>(vertices.size() / 3);
  std::vector<int> front;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d v(vertices[3 * i], vertices[3 * i + 1], vertices[3 * i + 2]);
    const Eigen::Vector3d nv(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
    if (nv.dot(eye - v) > 0) front.push_back(i);
  }
  // 4 cm cells, measured on bench_track (one thread, whole frame): 2 cm cells 68 ms, 4 cm
  // 53, 6 cm 54 (before the queries were sorted by cell); a second grid of 2 cm cells for
  // the 3x3x3 neighbourhood alone did not pay: a fifth of the queries (starts off by
  // centimetres, clothes 2.5 cm off the body) have no vertex passing the gate within it.
  const VertexGrid grid(vertices, normals, front, 0.04);
  const int w = obs.camera.width, h = obs.camera.height;
  std::vector<std::size_t> pixels;  // the sampled valid pixels, in image order
  for (int pv = 0; pv < h; pv += step)
    for (int pu = 0; pu < w; pu += step) {
      const std::size_t px = static_cast<std::size_t>(pv) * w + pu;
      if (obs.valid(px)) pixels.push_back(px);
    }
  // Queried in the grid's cell order (stable), so that each cell's neighbourhood is
  // gathered about once; the answers are kept per pixel and returned in image order.
  const std::vector<int> order = grid.cellOrder(pixels.size(), [&](std::size_t k) {
    return obs.points[pixels[k]].cast<double>();
  });
  std::vector<int> best(pixels.size(), -1);
  constexpr int kBlock = 256;
  const int queries = static_cast<int>(order.size());
  tbb::parallel_for(0, (queries + kBlock - 1) / kBlock, [&](int b) {
    VertexGrid::Neighbourhood near;
    for (int q = b * kBlock; q < std::min(queries, (b + 1) * kBlock); ++q) {
      const std::size_t px = pixels[order[q]];
      const Eigen::Vector3d u = obs.points[px].cast<double>(), nu = obs.normals[px].cast<double>();
      // The nearest front-facing vertex whose normal passes the gate (not the nearest,
      // then gated: a limb's depth must find the limb behind the torso's nearer vertices;
      // measured, the gated-nearest variant left 5 of 18 perturbed starts at 13-80 mm).
      best[order[q]] = grid.nearest(u, nu, gates.maxDistanceM, gates.minNormalCos, near);
    }
  });
  std::vector<DataPair> pairs;
  for (std::size_t k = 0; k < pixels.size(); ++k) {
    if (best[k] >= 0) pairs.push_back({best[k], obs.points[pixels[k]].cast<double>(), obs.normals[pixels[k]].cast<double>()});
  }
  return pairs;
}

std::vector<BehindPair> findBehindPairs(const DepthObservation& obs,
                                        const std::vector<double>& vertices,
                                        const std::vector<double>& normals,
                                        const PairGates& gates) {
  const int n = static_cast<int>(vertices.size() / 3), r = gates.behindSearchPx;
  return gatherBlocks<BehindPair>(n, 1024, [&](int begin, int end, std::vector<BehindPair>& pairs) {
  for (int i = begin; i < end; ++i) {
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
    const double front = nu.dot(v - u);
    if (!(front > gates.behindMarginM) || front > gates.behindMaxM) continue;
    const Eigen::Vector3d nv(normals[3 * i], normals[3 * i + 1], normals[3 * i + 2]);
    if (nv.dot(nu) < gates.minNormalCos) continue;  // not the surface u lies on
    pairs.push_back({i, u - nu * gates.behindSigmaM});
  }
  });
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
