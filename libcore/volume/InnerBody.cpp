#include "volume/InnerBody.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/MeshToVolume.h>

#include "body/Skinning.h"
#include "config/Config.h"
#include "volume/Envelope.h"

namespace simulcap {

namespace {

constexpr int kPoseUnknowns = 75;  // 24 joint increments (world axes) and the root translation

/// @brief Trilinear samples of a grid at world positions (one accessor, serial).
class Sampler {
 public:
  explicit Sampler(const openvdb::FloatGrid& grid) : acc_(grid.getConstAccessor()), sampler_(acc_, grid.transform()) {}
  float at(const Eigen::Vector3d& x) const { return sampler_.wsSample(openvdb::Vec3d(x.x(), x.y(), x.z())); }

 private:
  openvdb::FloatGrid::ConstAccessor acc_;
  openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> sampler_;
};

/// @brief The signed distance to the fused level set with a wide band: the magnitude from
/// OpenVDB's unsigned distance to the level set's mesh, the sign from the flood-filled TSDF.
/// (The TSDF itself saturates at the truncation, and the body lies up to several
/// centimetres behind loose cloth. levelSetRebuild and meshToSignedDistanceField were
/// tried: the mesh of a band grid is open where the band ends, and both then sign the
/// whole interior as outside.)
class SignedDistance {
 public:
  SignedDistance(const openvdb::FloatGrid& tsdf, double bandM)
      : unsigned_(unsignedField(tsdf, bandM)), magnitude_(*unsigned_), sign_(tsdf) {}
  double at(const Eigen::Vector3d& x) const {
    const double u = magnitude_.at(x);
    return sign_.at(x) < 0 ? -u : u;
  }

 private:
  static openvdb::FloatGrid::Ptr unsignedField(const openvdb::FloatGrid& tsdf, double bandM) {
    const TriMesh mesh = levelSetMesh(tsdf);
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    points.reserve(mesh.vertices.size());
    for (const Vec3f& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
    for (const Vec3i& f : mesh.faces) triangles.emplace_back(f[0], f[1], f[2]);
    const float band = static_cast<float>(bandM / tsdf.voxelSize()[0]);
    return openvdb::tools::meshToUnsignedDistanceField<openvdb::FloatGrid>(tsdf.transform(), points, triangles, {},
                                                                           band);
  }
  openvdb::FloatGrid::Ptr unsigned_;
  Sampler magnitude_, sign_;
};

enum class VertexData { kNone, kSkin, kCloth };

struct Residual {
  double r = 0, w = 0;  // residual value and the sqrt weight it carries
};

/// @brief The residuals of one vertex at distance @p d (see the header), summed squares.
double vertexEnergy(VertexData data, double d, const InnerBodyParams& p) {
  double e = 0;
  if (data == VertexData::kSkin) e += p.lambdaSkin * d * d;
  if (data == VertexData::kCloth) {
    const double r = d + p.clearanceM;
    e += (r > 0 ? p.lambdaOutside : p.lambdaPull) * r * r;
  }
  if (d > 0 && data != VertexData::kSkin) e += p.lambdaOutside * d * d;  // skin: the skin term holds both sides
  return e;
}

}  // namespace

InnerBodyParams InnerBodyParams::fromConfig(const Config& c) {
  InnerBodyParams p;
  p.clearanceM = c.get<double>("fuse.inner_body.clearance_m");
  p.maxDataDistanceM = c.get<double>("fuse.inner_body.max_data_distance_m");
  p.lambdaSkin = c.get<double>("fuse.inner_body.lambda_skin");
  p.lambdaPull = c.get<double>("fuse.inner_body.lambda_pull");
  p.lambdaOutside = c.get<double>("fuse.inner_body.lambda_outside");
  p.lambdaShape = c.get<double>("fuse.inner_body.lambda_shape");
  p.lambdaPose = c.get<double>("fuse.inner_body.lambda_pose");
  p.iterations = c.get<int>("fuse.inner_body.iterations");
  p.interiorBandM = c.get<double>("fuse.inner_body.interior_band_m");
  p.fitPose = c.get<bool>("fuse.inner_body.fit_pose");
  p.outsideToleranceM = c.get<double>("fuse.inner_body.outside_tolerance_m");
  p.poseOnlyIterations = c.get<int>("fuse.inner_body.pose_only_iterations");
  return p;
}

std::string InnerBodyParams::validate() const {
  if (!(clearanceM >= 0)) return "fuse.inner_body.clearance_m must be >= 0";
  if (!(maxDataDistanceM > 0)) return "fuse.inner_body.max_data_distance_m must be > 0";
  if (!(lambdaSkin >= 0) || !(lambdaPull >= 0) || !(lambdaOutside >= 0) || !(lambdaShape >= 0) || !(lambdaPose >= 0))
    return "fuse.inner_body.lambda_* must be >= 0";
  if (iterations < 0) return "fuse.inner_body.iterations must be >= 0";
  if (!(interiorBandM > 0)) return "fuse.inner_body.interior_band_m must be > 0";
  return "";
}

std::vector<float> signedDistancesTo(const openvdb::FloatGrid& tsdf, const std::vector<Vec3f>& points,
                                     double interiorBandM) {
  const SignedDistance d(tsdf, interiorBandM);
  std::vector<float> out(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) out[i] = d.at(points[i].cast<double>());
  return out;
}

InnerBodyResult fitInnerBody(const BodyModel& model, const BodyPose& startPose, const Eigen::Matrix4d& worldToMain,
                             const openvdb::FloatGrid& tsdf, const openvdb::FloatGrid& weight,
                             const std::array<openvdb::FloatGrid::Ptr, 3>& labels, const InnerBodyParams& params,
                             const Eigen::VectorXd& startBeta) {
  if (model.shapeCount() == 0) throw std::invalid_argument("fitInnerBody: the model has no shape blend shapes");
  if (const std::string problem = params.validate(); !problem.empty()) throw std::invalid_argument(problem);
  for (const auto& g : labels)
    if (!g) throw std::invalid_argument("fitInnerBody: a label grid is missing");
  const int S = model.shapeCount(), n = model.vertexCount(), N = kPoseUnknowns + S;
  const Eigen::Matrix3d R = worldToMain.topLeftCorner<3, 3>();
  const Eigen::Vector3d T = worldToMain.topRightCorner<3, 1>();
  const SignedDistance D(tsdf, params.interiorBandM);
  const Sampler W(weight), upper(*labels[0]), lower(*labels[1]), skin(*labels[2]);
  const double h = 0.5 * tsdf.voxelSize()[0];
  auto gradient = [&](const Eigen::Vector3d& x) {
    Eigen::Vector3d g;
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[a] = h;
      g[a] = (D.at(x + e) - D.at(x - e)) / (2 * h);
    }
    return g;
  };

  const SkinningModel skinning = SkinningModel::prepare(model);
  SkinningWorkspace ws(skinning);
  InnerBodyResult res;
  if (startBeta.size() != 0 && startBeta.size() != S) throw std::invalid_argument("fitInnerBody: startBeta of another size");
  res.beta = startBeta.size() ? startBeta : Eigen::VectorXd::Zero(S);
  res.pose = startPose;
  std::vector<VertexData> data(n, VertexData::kNone);
  std::vector<Eigen::Vector3d> x(n);
  std::vector<double> d(n);
  // Posed canonical vertices and their distances at (pose, beta); the energy at @p data.
  auto evaluate = [&](const BodyPose& pose, const Eigen::VectorXd& beta, unsigned outputs) {
    skinBody(skinning, pose, beta, ws, outputs);
    double e = params.lambdaShape * beta.squaredNorm();
    for (int i = 0; i < n; ++i) {
      x[i] = R * ws.vertex(i) + T;
      d[i] = D.at(x[i]);
      e += vertexEnergy(data[i], d[i], params);
    }
    return e;
  };
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> J(3, N);
  double mu = 1e-4;
  for (int it = 0; it <= params.iterations; ++it) {
    evaluate(res.pose, res.beta, kSkinAllJacobians);
    // Labels at each vertex's closest fused surface point (observed, within reach).
    res.skinVertices = res.clothVertices = res.withoutData = 0;
    for (int i = 0; i < n; ++i) {
      data[i] = VertexData::kNone;
      if (std::abs(d[i]) < params.maxDataDistanceM) {
        const Eigen::Vector3d g = gradient(x[i]);
        if (g.norm() > 0.5) {  // inside the rebuilt band (flat beyond it)
          const Eigen::Vector3d p = x[i] - d[i] * g.normalized();
          if (W.at(p) > 0) {
            const float fu = upper.at(p), fl = lower.at(p), fs = skin.at(p);
            if (fu + fl + fs > 0) data[i] = fs >= fu && fs >= fl ? VertexData::kSkin : VertexData::kCloth;
          }
        }
      }
      res.skinVertices += data[i] == VertexData::kSkin;
      res.clothVertices += data[i] == VertexData::kCloth;
      res.withoutData += data[i] == VertexData::kNone;
    }
    double energy = params.lambdaShape * res.beta.squaredNorm();
    for (int i = 0; i < n; ++i) energy += vertexEnergy(data[i], d[i], params);
    if (it == 0) res.energyStart = energy;
    res.energyEnd = energy;
    if (it == params.iterations) break;
    if (it == params.poseOnlyIterations) mu = 1e-4;  // the shape joins: a fresh damping
    // Normal equations: each residual r = w (d + offset), its row w n^T R J_v.
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(N, N);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(N);
    for (int i = 0; i < n; ++i) {
      double w2 = 0, r = 0;  // summed weight and weighted residual of this vertex's terms
      if (data[i] == VertexData::kSkin) w2 += params.lambdaSkin, r += params.lambdaSkin * d[i];
      if (data[i] == VertexData::kCloth) {
        const double rc = d[i] + params.clearanceM, l = rc > 0 ? params.lambdaOutside : params.lambdaPull;
        w2 += l, r += l * rc;
      }
      if (d[i] > 0 && data[i] != VertexData::kSkin) w2 += params.lambdaOutside, r += params.lambdaOutside * d[i];
      if (w2 == 0) continue;
      const Eigen::Vector3d nrm = gradient(x[i]);
      denseVertexJacobian(skinning, ws, i, J);
      const Eigen::RowVectorXd row = nrm.transpose() * R * J;
      H.selfadjointView<Eigen::Lower>().rankUpdate(row.transpose(), w2);
      g += r * row.transpose();
    }
    H = H.selfadjointView<Eigen::Lower>();
    for (int k = 0; k < 72; ++k) H(k, k) += params.lambdaPose;
    for (int k = 72; k < 75; ++k) H(k, k) += params.lambdaPose;
    H.bottomRightCorner(S, S).diagonal().array() += params.lambdaShape;
    g.tail(S) += params.lambdaShape * res.beta;
    if (it < params.poseOnlyIterations) {  // the shape held
      H.bottomRows(S).setZero(), H.rightCols(S).setZero();
      H.bottomRightCorner(S, S).setIdentity();
      g.tail(S).setZero();
    }
    if (!params.fitPose) {  // the root translation and the shape only
      H.topRows(72).setZero(), H.leftCols(72).setZero();
      H.topLeftCorner(72, 72).setIdentity();
      g.head(72).setZero();
    }
    bool accepted = false;
    for (int tries = 0; tries < 8 && !accepted; ++tries) {
      Eigen::MatrixXd A = H;
      A.diagonal().array() += mu * (1.0 + H.diagonal().array());
      const Eigen::VectorXd step = -A.ldlt().solve(g);
      BodyPose pose = res.pose;
      applyPoseIncrement(step.data(), pose);
      const Eigen::VectorXd beta = res.beta + step.tail(S);
      const double e = evaluate(pose, beta, kSkinVertices);
      if (e < energy) {
        res.pose = pose, res.beta = beta;
        mu = std::max(1e-8, mu * 0.3);
        accepted = true;
        ++res.iterations;
      } else {
        mu *= 10;
      }
    }
    if (!accepted) {
      if (it >= params.poseOnlyIterations) break;
      it = params.poseOnlyIterations - 1;  // the pose has converged: on to the shape
    }
  }
  evaluate(res.pose, res.beta, kSkinVertices);
  res.posed.faces = model.faces;
  res.posed.vertices.resize(n);
  res.signedDistance.resize(n);
  int outside = 0;
  for (int i = 0; i < n; ++i) {
    res.posed.vertices[i] = x[i].cast<float>();
    res.signedDistance[i] = static_cast<float>(d[i]);
    outside += d[i] > params.outsideToleranceM;
  }
  res.outsideShare = static_cast<double>(outside) / n;
  return res;
}

}  // namespace simulcap
