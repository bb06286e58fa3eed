#include "body/PosePrior.h"

#include "config/Config.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <limits>
#include <random>

#include "base/Error.h"
#include "base/Json.h"

namespace simulcap {

namespace {

constexpr double kLog2Pi = 1.8378770664093453;

/// @brief Deterministic k-means++ seeding followed by a few Lloyd iterations.
std::vector<int> kmeansLabels(const Eigen::MatrixXd& x, int k, unsigned seed) {
  const int n = static_cast<int>(x.cols());
  std::mt19937 rng(seed);
  std::vector<Eigen::VectorXd> centers;
  centers.push_back(x.col(std::uniform_int_distribution<int>(0, n - 1)(rng)));
  std::vector<double> d2(n, std::numeric_limits<double>::max());
  while (static_cast<int>(centers.size()) < k) {
    double total = 0;
    for (int i = 0; i < n; ++i) {
      d2[i] = std::min(d2[i], (x.col(i) - centers.back()).squaredNorm());
      total += d2[i];
    }
    double pick = std::uniform_real_distribution<double>(0, total)(rng);
    int chosen = n - 1;
    for (int i = 0; i < n; ++i) {
      pick -= d2[i];
      if (pick <= 0) {
        chosen = i;
        break;
      }
    }
    centers.push_back(x.col(chosen));
  }
  std::vector<int> label(n, 0);
  for (int iter = 0; iter < 20; ++iter) {
    for (int i = 0; i < n; ++i) {
      double best = std::numeric_limits<double>::max();
      for (int c = 0; c < k; ++c) {
        const double d = (x.col(i) - centers[c]).squaredNorm();
        if (d < best) best = d, label[i] = c;
      }
    }
    for (int c = 0; c < k; ++c) {
      Eigen::VectorXd sum = Eigen::VectorXd::Zero(x.rows());
      int count = 0;
      for (int i = 0; i < n; ++i) {
        if (label[i] == c) sum += x.col(i), ++count;
      }
      if (count > 0) centers[c] = sum / count;
    }
  }
  return label;
}

/// @brief Sigma = (1 - a) S + a diag(S) + eps I.
Eigen::MatrixXd regularise(const Eigen::MatrixXd& s, const PosePriorFitOptions& o) {
  Eigen::MatrixXd out = (1.0 - o.shrinkage) * s;
  out.diagonal() += o.shrinkage * s.diagonal();
  out.diagonal().array() += o.varianceFloor;
  return out;
}

}  // namespace

std::vector<int> PosePrior::defaultJoints() {
  std::vector<int> j;
  for (int k = 1; k < kJointCount; ++k) {
    if (k != kLeftHand && k != kRightHand) j.push_back(k);
  }
  return j;
}

void PosePrior::finalize() {
  const int k = componentCount();
  choleskyT_.assign(k, {});
  negLogC_.assign(k, 0.0);
  for (int c = 0; c < k; ++c) {
    const Eigen::LLT<Eigen::MatrixXd> llt(covariances_[c]);
    if (llt.info() != Eigen::Success) throw std::runtime_error("pose prior: covariance not SPD");
    // Sigma = U U^T (U lower) => Sigma^-1 = U^-T U^-1 = L L^T with L = U^-T, L^T = U^-1.
    const Eigen::MatrixXd u = llt.matrixL();
    choleskyT_[c] = u.triangularView<Eigen::Lower>().solve(
        Eigen::MatrixXd::Identity(dimension(), dimension()));
    const double logDet = 2.0 * u.diagonal().array().log().sum();
    negLogC_[c] = -std::log(weights_[c]) + 0.5 * logDet;
  }
  minNegLogC_ = *std::min_element(negLogC_.begin(), negLogC_.end());
}

PosePrior PosePrior::fit(const Eigen::MatrixXd& x, const std::vector<int>& joints,
                         const PosePriorFitOptions& o) {
  const int d = static_cast<int>(x.rows()), n = static_cast<int>(x.cols()), k = o.components;
  if (d != static_cast<int>(3 * joints.size())) throw std::invalid_argument("prior: rows != 3 joints");
  if (n < 2 * k) throw std::invalid_argument("prior: too few samples for the components");

  PosePrior p;
  p.joints_ = joints;
  p.weights_.assign(k, 1.0 / k);
  p.means_.assign(k, Eigen::VectorXd::Zero(d));
  p.covariances_.assign(k, Eigen::MatrixXd::Identity(d, d));

  // Start: hard k-means responsibilities.
  Eigen::MatrixXd resp = Eigen::MatrixXd::Zero(k, n);
  const std::vector<int> labels = kmeansLabels(x, k, o.seed);
  for (int i = 0; i < n; ++i) resp(labels[i], i) = 1.0;

  double previous = -std::numeric_limits<double>::infinity();
  for (int iter = 0; iter < o.iterations; ++iter) {
    // M step.
    for (int c = 0; c < k; ++c) {
      const double nk = std::max(resp.row(c).sum(), 1e-9);
      p.weights_[c] = nk / n;
      p.means_[c] = (x * resp.row(c).transpose()) / nk;
      const Eigen::MatrixXd centered = x.colwise() - p.means_[c];
      const Eigen::MatrixXd s =
          (centered * resp.row(c).asDiagonal() * centered.transpose()) / nk;
      p.covariances_[c] = regularise(s, o);
    }
    p.finalize();
    // E step with log-sum-exp; log N_c(x) = -(d/2) log 2pi - 1/2 logdet - 1/2 maha.
    double logLikelihood = 0;
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd logp(k);
      for (int c = 0; c < k; ++c) {
        const double maha = (p.choleskyT_[c] * (x.col(i) - p.means_[c])).squaredNorm();
        logp[c] = -p.negLogC_[c] - 0.5 * maha - 0.5 * d * kLog2Pi;
      }
      const double top = logp.maxCoeff();
      const double lse = top + std::log((logp.array() - top).exp().sum());
      resp.col(i) = (logp.array() - lse).exp();
      logLikelihood += lse;
    }
    if (logLikelihood - previous < 1e-6 * std::abs(logLikelihood)) break;
    previous = logLikelihood;
  }
  return p;
}

Eigen::VectorXd PosePrior::select(const BodyPose& pose) const {
  Eigen::VectorXd theta(dimension());
  for (std::size_t j = 0; j < joints_.size(); ++j) theta.segment<3>(3 * j) = pose.rotations[joints_[j]];
  return theta;
}

double PosePrior::energy(const Eigen::VectorXd& theta, int* component) const {
  double best = std::numeric_limits<double>::infinity();
  for (int c = 0; c < componentCount(); ++c) {
    const double e = 0.5 * (choleskyT_[c] * (theta - means_[c])).squaredNorm() + negLogC_[c];
    if (e < best) {
      best = e;
      if (component) *component = c;
    }
  }
  return best;
}

void PosePrior::residual(const double* theta, double* r, double* jacobian, int component) const {
  const int d = dimension();
  const Eigen::Map<const Eigen::VectorXd> t(theta, d);
  int k = component;
  if (k < 0) energy(t, &k);
  if (k >= componentCount()) {
    throw std::invalid_argument("PosePrior::residual: component " + std::to_string(k) + " of " +
                                std::to_string(componentCount()));
  }
  const double s = std::sqrt(0.5);
  Eigen::Map<Eigen::VectorXd>(r, d) = s * (choleskyT_[k] * (t - means_[k]));
  r[d] = std::sqrt(std::max(0.0, negLogC_[k] - minNegLogC_));
  if (jacobian) {
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jac(
        jacobian, d + 1, d);
    jac.topRows(d) = s * choleskyT_[k];
    jac.row(d).setZero();
  }
}

void PosePrior::write(const std::filesystem::path& file) const {
  OrderedJson j;
  j["format"] = "simulcap-pose-prior";
  j["version"] = 1;
  j["description"] =
      "Gaussian mixture over stacked axis-angle joint rotations (radians); energy = "
      "min_k 1/2 (x-mu_k)^T inv(Sigma_k) (x-mu_k) - log(w_k / sqrt(det Sigma_k))";
  OrderedJson names = OrderedJson::array();
  for (int jt : joints_) names.push_back(kJointNames[jt]);
  j["joints"] = names;
  OrderedJson comps = OrderedJson::array();
  for (int c = 0; c < componentCount(); ++c) {
    OrderedJson comp;
    comp["weight"] = weights_[c];
    comp["mean"] = std::vector<double>(means_[c].data(), means_[c].data() + dimension());
    std::vector<double> cov;
    for (int a = 0; a < dimension(); ++a) {
      for (int b = 0; b <= a; ++b) cov.push_back(covariances_[c](a, b));
    }
    comp["covariance_lower"] = cov;  // row-major lower triangle
    comps.push_back(comp);
  }
  j["components"] = comps;
  writeJsonAtomic(file, j);
}

PosePrior PosePrior::read(const std::filesystem::path& file) {
  const OrderedJson j = readJsonFile(file);
  if (!j.is_object() || j.value("format", "") != "simulcap-pose-prior") {
    throw InputError(file, "not a simulcap pose prior (\"format\" must be \"simulcap-pose-prior\")");
  }
  PosePrior p;
  const OrderedJson& names = j.at("joints");
  for (const auto& n : names) {
    const int idx = n.is_string() ? jointIndex(n.get<std::string>()) : -1;
    if (idx < 0) throw InputError(file, "unknown joint name " + n.dump());
    p.joints_.push_back(idx);
  }
  const int d = p.dimension();
  if (!j.contains("components") || !j["components"].is_array() || j["components"].empty()) {
    throw InputError(file, "no components");
  }
  int c = 0;
  for (const auto& comp : j["components"]) {
    const std::string where = "component " + std::to_string(c++);
    const double w = jsonField<double>(comp, "weight", file);
    const auto mean = jsonField<std::vector<double>>(comp, "mean", file);
    const auto cov = jsonField<std::vector<double>>(comp, "covariance_lower", file);
    if (!(w > 0)) throw InputError(file, where + ": weight must be positive");
    if (static_cast<int>(mean.size()) != d) throw InputError(file, where + ": mean needs " + std::to_string(d) + " numbers");
    if (static_cast<int>(cov.size()) != d * (d + 1) / 2) {
      throw InputError(file, where + ": covariance_lower needs " + std::to_string(d * (d + 1) / 2) + " numbers");
    }
    p.weights_.push_back(w);
    p.means_.push_back(Eigen::Map<const Eigen::VectorXd>(mean.data(), d));
    Eigen::MatrixXd s(d, d);
    int i = 0;
    for (int a = 0; a < d; ++a) {
      for (int b = 0; b <= a; ++b) s(a, b) = s(b, a) = cov[i++];
    }
    if (Eigen::LLT<Eigen::MatrixXd>(s).info() != Eigen::Success) {
      throw InputError(file, where + ": covariance is not positive definite");
    }
    p.covariances_.push_back(s);
  }
  double total = 0;
  for (double w : p.weights_) total += w;
  if (std::abs(total - 1.0) > 1e-6) throw InputError(file, "component weights sum to " + std::to_string(total));
  p.finalize();
  return p;
}

Eigen::MatrixXd posePriorSamples(const std::vector<PoseSequence>& clips,
                                 const std::vector<int>& joints, int stride) {
  stride = std::max(1, stride);
  std::vector<const BodyPose*> chosen;
  for (const PoseSequence& clip : clips) {
    for (std::size_t f = 0; f < clip.frames.size(); f += stride) chosen.push_back(&clip.frames[f]);
  }
  Eigen::MatrixXd x(3 * joints.size(), chosen.size());
  for (std::size_t i = 0; i < chosen.size(); ++i) {
    for (std::size_t j = 0; j < joints.size(); ++j) {
      x.col(i).segment<3>(3 * j) = chosen[i]->rotations[joints[j]];
    }
  }
  return x;
}

Eigen::MatrixXd randomRotationSamples(int jointCount, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> angle(0.0, M_PI);
  Eigen::MatrixXd x(3 * jointCount, count);
  for (int i = 0; i < count; ++i) {
    for (int j = 0; j < jointCount; ++j) {
      Eigen::Vector3d axis(gauss(rng), gauss(rng), gauss(rng));
      x.col(i).segment<3>(3 * j) = angle(rng) * axis.normalized();
    }
  }
  return x;
}

namespace {
double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
}  // namespace

std::vector<PosePriorFold> leaveOneClipOut(const std::vector<PoseSequence>& clips,
                                           const std::vector<int>& joints, int stride,
                                           const PosePriorFitOptions& options) {
  std::vector<PosePriorFold> folds;
  const Eigen::MatrixXd random = randomRotationSamples(static_cast<int>(joints.size()), 2000, 7);
  for (std::size_t out = 0; out < clips.size(); ++out) {
    std::vector<PoseSequence> train;
    for (std::size_t c = 0; c < clips.size(); ++c) {
      if (c != out) train.push_back(clips[c]);
    }
    const PosePrior prior = PosePrior::fit(posePriorSamples(train, joints, stride), joints, options);
    const Eigen::MatrixXd test = posePriorSamples({clips[out]}, joints, stride);
    std::vector<double> heldOut, rnd;
    for (Eigen::Index i = 0; i < test.cols(); ++i) heldOut.push_back(prior.energy(test.col(i)));
    for (Eigen::Index i = 0; i < random.cols(); ++i) rnd.push_back(prior.energy(random.col(i)));
    PosePriorFold fold;
    fold.heldOut = clips[out].source;
    fold.frames = static_cast<int>(test.cols());
    fold.medianHeldOut = median(heldOut);
    fold.medianRandom = median(rnd);
    fold.worseThanRandom =
        static_cast<double>(std::count_if(heldOut.begin(), heldOut.end(),
                                          [&](double e) { return e > fold.medianRandom; })) /
        std::max<std::size_t>(1, heldOut.size());
    folds.push_back(fold);
  }
  return folds;
}

std::filesystem::path defaultPosePriorFile() {
  return Config::defaultDirectory().parent_path() / "datasets" / "body" / "pose_prior.json";
}

}  // namespace simulcap
