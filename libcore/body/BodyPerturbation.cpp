#include "body/BodyPerturbation.h"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "body/BodyModelIO.h"
#include "body/Skeleton.h"

namespace simulcap {
namespace {

using Vec3 = Eigen::Vector3d;

/// splitmix64 with a Box-Muller normal (deterministic across standard libraries).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in (0, 1).
  double uniform() {
    return (static_cast<double>(next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  double normal() {
    if (hasSpare_) {
      hasSpare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(uniform())),
                 a = 2.0 * 3.14159265358979323846 * uniform();
    spare_ = r * std::sin(a);
    hasSpare_ = true;
    return r * std::cos(a);
  }
  /// Random sign times a magnitude uniform in [0.5, 1] times @p scale.
  double signedMagnitude(double scale) {
    const double sign = uniform() < 0.5 ? -1.0 : 1.0;
    return sign * (0.5 + 0.5 * uniform()) * scale;
  }

 private:
  std::uint64_t state_;
  double spare_ = 0;
  bool hasSpare_ = false;
};

double smoothstep(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

std::vector<Vec3> vertexNormals(const std::vector<Vec3>& v, const std::vector<Vec3i>& faces) {
  std::vector<Vec3> n(v.size(), Vec3::Zero());
  for (const Vec3i& f : faces) {
    const Vec3 c = (v[f[1]] - v[f[0]]).cross(v[f[2]] - v[f[0]]);
    for (int k = 0; k < 3; ++k) n[f[k]] += c;
  }
  for (Vec3& x : n) {
    const double l = x.norm();
    if (l > 0) x /= l;
  }
  return n;
}

/// Lumped (barycentric) vertex areas and the cotangent stiffness matrix (negative
/// cotangents clamped to 0, so M + tK is an M-matrix and diffusion stays a smoothing).
void cotangentOperators(const std::vector<Vec3>& v, const std::vector<Vec3i>& faces,
                        Eigen::VectorXd& mass, Eigen::SparseMatrix<double>& stiffness) {
  const int n = static_cast<int>(v.size());
  mass = Eigen::VectorXd::Zero(n);
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(faces.size() * 12);
  for (const Vec3i& f : faces) {
    const double area = 0.5 * (v[f[1]] - v[f[0]]).cross(v[f[2]] - v[f[0]]).norm();
    for (int k = 0; k < 3; ++k) mass[f[k]] += area / 3.0;
    for (int k = 0; k < 3; ++k) {
      const int i = f[(k + 1) % 3], j = f[(k + 2) % 3], o = f[k];
      const Vec3 a = v[i] - v[o], b = v[j] - v[o];
      const double s = a.cross(b).norm();
      const double w = s > 1e-20 ? std::max(0.0, 0.5 * a.dot(b) / s) : 0.0;
      t.emplace_back(i, j, -w);
      t.emplace_back(j, i, -w);
      t.emplace_back(i, i, w);
      t.emplace_back(j, j, w);
    }
  }
  stiffness.resize(n, n);
  stiffness.setFromTriplets(t.begin(), t.end());
}

/// Uniform grid over the vertices for radius queries.
class VertexGrid {
 public:
  VertexGrid(const std::vector<Vec3>& v, double cell) : v_(v), cell_(cell) {
    for (int i = 0; i < static_cast<int>(v.size()); ++i) cells_[key(coord(v[i]))].push_back(i);
  }
  /// Calls fn(j) for every vertex j within @p radius (<= cell) of @p p.
  template <class Fn>
  void forEachNear(const Vec3& p, double radius, Fn&& fn) const {
    const Eigen::Vector3i c = coord(p);
    const double r2 = radius * radius;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (int j : it->second)
            if ((v_[j] - p).squaredNorm() <= r2) fn(j);
        }
  }

 private:
  Eigen::Vector3i coord(const Vec3& p) const {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / cell_)),
                           static_cast<int>(std::floor(p.y() / cell_)),
                           static_cast<int>(std::floor(p.z() / cell_)));
  }
  static std::int64_t key(const Eigen::Vector3i& c) {
    return ((static_cast<std::int64_t>(c.x()) & 0x1FFFFF) << 42) |
           ((static_cast<std::int64_t>(c.y()) & 0x1FFFFF) << 21) |
           (static_cast<std::int64_t>(c.z()) & 0x1FFFFF);
  }
  const std::vector<Vec3>& v_;
  double cell_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
};

/// Weighted mean and RMS of @p x with weights @p w.
double weightedMean(const Eigen::VectorXd& x, const Eigen::VectorXd& w) {
  return x.dot(w) / w.sum();
}

}  // namespace

double shapeSpaceResidual(const BodyModel& model, const std::vector<Vec3f>& vertices,
                          bool fitTranslation, Eigen::VectorXd* betaOut) {
  const int n = model.vertexCount();
  if (static_cast<int>(vertices.size()) != n)
    throw std::invalid_argument("shapeSpaceResidual: " + std::to_string(vertices.size()) +
                                " vertices for a model of " + std::to_string(n));
  const int s = model.shapeCount(), cols = s + (fitTranslation ? 3 : 0);
  Eigen::VectorXd b(3 * n);
  for (int i = 0; i < n; ++i)
    b.segment<3>(3 * i) = (vertices[i] - model.templateVertices[i]).cast<double>();
  Eigen::VectorXd r = b;
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(s);
  if (cols > 0) {
    Eigen::MatrixXd a(3 * n, cols);
    if (s > 0) a.leftCols(s) = model.shapeDirs.cast<double>();
    if (fitTranslation)
      for (int i = 0; i < n; ++i) a.block<3, 3>(3 * i, s).setIdentity();
    const Eigen::VectorXd x = a.colPivHouseholderQr().solve(b);
    r = b - a * x;
    beta = x.head(s);
  }
  if (betaOut) *betaOut = beta;
  return std::sqrt(r.squaredNorm() / std::max(1, n));
}

BodyModel perturbBody(const BodyModel& model, const Eigen::VectorXd& beta,
                      const BodyPerturbationOptions& o, std::uint32_t seed,
                      BodyPerturbationInfo* info) {
  if (const std::string problem = validateBodyModel(model); !problem.empty())
    throw std::invalid_argument("perturbBody: invalid model: " + problem);
  const int n = model.vertexCount(), S = model.shapeCount();
  if (beta.size() != 0 && beta.size() != S)
    throw std::invalid_argument("perturbBody: beta has " + std::to_string(beta.size()) +
                                " coefficients, the model " + std::to_string(S));
  if (!(o.surfaceRms >= 0) || !(o.surfaceMax >= 0) || !(o.noiseLengthScale > 0) ||
      o.diffusionSteps < 1 || !(o.clearanceFraction > 0) || !(o.floorBand >= 0) ||
      !(o.proportionScale >= 0 && o.proportionScale < 0.2) ||
      !(o.torsoScale >= 0 && o.torsoScale < 0.2))
    throw std::invalid_argument("perturbBody: bad options");

  // Rest template at beta and its regressed joints.
  std::vector<Vec3> v0(n);
  for (int i = 0; i < n; ++i) {
    Vec3 x = model.templateVertices[i].cast<double>();
    if (beta.size() == S && S > 0) x += model.shapeDirs.middleRows(3 * i, 3).cast<double>() * beta;
    v0[i] = x;
  }
  std::array<Vec3, kJointCount> joints;
  for (int k = 0; k < kJointCount; ++k) {
    joints[k].setZero();
    for (const auto& [i, w] : model.jointRegressor[k]) joints[k] += static_cast<double>(w) * v0[i];
  }

  Rng rng(seed);

  // (b) Proportions: a linear map per joint about the joint, children following.
  std::array<Eigen::Matrix3d, kJointCount> linear;
  linear.fill(Eigen::Matrix3d::Identity());
  std::vector<double> boneScale(kJointCount, 1.0);
  auto stretch = [&](int joint, int child, double e) {
    const Vec3 bone = joints[child] - joints[joint];
    const double len = bone.norm();
    if (len < 1e-6) return 0.0;
    const Vec3 u = bone / len;
    linear[joint] = Eigen::Matrix3d::Identity() + e * u * u.transpose();
    boneScale[joint] = 1.0 + e;
    return len;
  };
  const int pairs[4][3] = {{kLeftShoulder, kLeftElbow, kLeftWrist},
                           {kRightShoulder, kRightElbow, kRightWrist},
                           {kLeftHip, kLeftKnee, kLeftAnkle},
                           {kRightHip, kRightKnee, kRightAnkle}};
  for (const auto& p : pairs) {
    const double e1 = rng.signedMagnitude(o.proportionScale);
    const double l1 = (joints[p[1]] - joints[p[0]]).norm(),
                 l2 = (joints[p[2]] - joints[p[1]]).norm();
    stretch(p[0], p[1], e1);
    if (l2 > 1e-6) stretch(p[1], p[2], -e1 * l1 / l2);
  }
  const double ex = rng.signedMagnitude(o.torsoScale), ez = -ex;
  for (int k : {kPelvis, kSpine1, kSpine2, kSpine3})
    linear[k] = Eigen::Vector3d(1.0 + ex, 1.0, 1.0 + ez).asDiagonal();
  std::array<Vec3, kJointCount> origin;  // A_k(J_k)
  for (int k = 0; k < kJointCount; ++k) {
    const int parent = kJointParents[k];
    origin[k] = parent < 0 ? joints[k]
                           : Vec3(origin[parent] + linear[parent] * (joints[k] - joints[parent]));
  }
  std::vector<Vec3> v1(n);
  for (int i = 0; i < n; ++i) {
    Vec3 x = Vec3::Zero();
    for (int s = 0; s < kMaxInfluences; ++s) {
      const double w = model.skinWeights[i][s];
      if (w == 0.0) continue;
      const int k = model.skinJoints[i][s];
      x += w * (origin[k] + linear[k] * (v0[i] - joints[k]));
    }
    v1[i] = x;
  }

  // (a) Smooth noise along the normals of the proportioned body.
  const std::vector<Vec3> normal = vertexNormals(v1, model.faces);
  Eigen::VectorXd mass;
  Eigen::SparseMatrix<double> stiffness;
  cotangentOperators(v1, model.faces, mass, stiffness);
  for (int i = 0; i < n; ++i) mass[i] = std::max(mass[i], 1e-12);
  Eigen::SparseMatrix<double> massMatrix(n, n);
  {
    std::vector<Eigen::Triplet<double>> t;
    for (int i = 0; i < n; ++i) t.emplace_back(i, i, mass[i]);
    massMatrix.setFromTriplets(t.begin(), t.end());
  }
  auto diffuse = [&](Eigen::VectorXd f, double totalTime, int steps) {
    const Eigen::SparseMatrix<double> a = massMatrix + (totalTime / steps) * stiffness;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(a);
    if (solver.info() != Eigen::Success) throw std::runtime_error("perturbBody: diffusion failed");
    for (int s = 0; s < steps; ++s) f = solver.solve(Eigen::VectorXd(mass.cwiseProduct(f)));
    return f;
  };
  // Displacement directions: the vertex normals smoothed over ~normalSmoothing (a crinkle
  // of the mesh, e.g. where the finer hand triangles meet the forearm, would otherwise
  // fan the offsets out or fold them where it is concave).
  std::vector<Vec3> direction = normal;
  if (o.normalSmoothing > 0) {
    Eigen::MatrixXd nm(n, 3);
    for (int i = 0; i < n; ++i) nm.row(i) = normal[i].transpose();
    for (int c = 0; c < 3; ++c)
      nm.col(c) = diffuse(nm.col(c), 0.5 * o.normalSmoothing * o.normalSmoothing, 3);
    for (int i = 0; i < n; ++i) {
      const Vec3 x = nm.row(i).transpose();
      direction[i] = x.norm() > 1e-9 ? Vec3(x.normalized()) : normal[i];
    }
  }
  Eigen::VectorXd noise(n);
  for (int i = 0; i < n; ++i) noise[i] = rng.normal() / std::sqrt(mass[i]);
  noise = diffuse(noise, 0.5 * o.noiseLengthScale * o.noiseLengthScale, o.diffusionSteps);
  noise.array() -= weightedMean(noise, mass);
  const double noiseRms = std::sqrt(weightedMean(noise.cwiseAbs2(), mass));
  if (noiseRms > 0) noise /= noiseRms;

  // Envelopes: outward limited by the gap in front, inward by the thickness behind.
  const double search = 1.2 * o.surfaceMax / o.clearanceFraction;
  const double erosion = std::min(0.5 * o.noiseLengthScale, search);
  const double cell = std::max({search, erosion, 1e-3});
  const VertexGrid grid(v1, cell);
  Eigen::VectorXd gap = Eigen::VectorXd::Constant(n, search), thick = gap;
  for (int i = 0; i < n; ++i) {
    grid.forEachNear(v1[i], search, [&](int j) {
      const Vec3 d = v1[j] - v1[i];
      const double dist = d.norm();
      if (dist < 1e-9) return;
      const double c = d.dot(normal[i]) / dist;
      if (c > 0.8 && normal[j].dot(d) < 0) gap[i] = std::min(gap[i], dist);
      if (c < -0.8 && normal[j].dot(d) > 0) thick[i] = std::min(thick[i], dist);
    });
  }
  double floorY = v1[0].y();
  for (const Vec3& x : v1) floorY = std::min(floorY, x.y());
  auto envelope = [&](const Eigen::VectorXd& clearance) {
    Eigen::VectorXd e(n);
    for (int i = 0; i < n; ++i) e[i] = std::min(o.surfaceMax, o.clearanceFraction * clearance[i]);
    Eigen::VectorXd eroded = e;
    for (int i = 0; i < n; ++i)
      grid.forEachNear(v1[i], erosion, [&](int j) { eroded[i] = std::min(eroded[i], e[j]); });
    eroded = diffuse(eroded, 0.25 * erosion * erosion, 2);
    for (int i = 0; i < n; ++i) {
      const double floor = o.floorBand > 0 ? smoothstep((v1[i].y() - floorY) / o.floorBand) : 1.0;
      eroded[i] = std::clamp(eroded[i], 0.0, o.surfaceMax) * floor;
    }
    return eroded;
  };
  const Eigen::VectorXd outward = envelope(gap), inward = envelope(thick);
  const Eigen::VectorXd middle = 0.5 * (outward + inward);
  const double middleMean = weightedMean(middle, mass);

  auto displacement = [&](double s) {
    Eigen::VectorXd d(n);
    for (int i = 0; i < n; ++i) {
      const double e = noise[i] >= 0 ? outward[i] : inward[i];
      d[i] = e > 1e-12 ? e * std::tanh(s * noise[i] / e) : 0.0;
    }
    if (middleMean > 0) d -= (weightedMean(d, mass) / middleMean) * middle;
    return d;
  };
  auto areaRms = [&](const Eigen::VectorXd& d) {
    return std::sqrt(weightedMean(d.cwiseAbs2(), mass));
  };
  double lo = 0.0, hi = std::max(1e-6, 100.0 * o.surfaceRms);
  if (areaRms(displacement(hi)) <= o.surfaceRms) {
    lo = hi;  // the envelope cannot give that much: take the most it gives
  } else {
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (areaRms(displacement(mid)) < o.surfaceRms ? lo : hi) = mid;
    }
  }
  const Eigen::VectorXd d =
      o.surfaceRms > 0 ? displacement(0.5 * (lo + hi)) : Eigen::VectorXd::Zero(n);

  BodyModel out = model;
  out.name = model.name + "-perturbed-" + std::to_string(seed);
  out.shapeDirs.setZero();
  double sumA = 0, maxA = 0, sumB = 0, maxB = 0, sumT = 0, maxT = 0;
  for (int i = 0; i < n; ++i) {
    const Vec3 x = v1[i] + d[i] * direction[i];
    out.templateVertices[i] = x.cast<float>();
    sumA += d[i] * d[i], maxA = std::max(maxA, std::abs(d[i]));
    const double b = (v1[i] - v0[i]).norm(), t = (x - v0[i]).norm();
    sumB += b * b, maxB = std::max(maxB, b);
    sumT += t * t, maxT = std::max(maxT, t);
  }
  if (info) {
    info->surfaceRmsArea = areaRms(d);
    info->surfaceRms = std::sqrt(sumA / n);
    info->surfaceMax = maxA;
    info->proportionRms = std::sqrt(sumB / n);
    info->proportionMax = maxB;
    info->totalRms = std::sqrt(sumT / n);
    info->totalMax = maxT;
    info->boneScale = boneScale;
    info->torsoWidthScale = 1.0 + ex;
    info->torsoDepthScale = 1.0 + ez;
  }
  return out;
}

}  // namespace simulcap
