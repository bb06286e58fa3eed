#include "parse/ColorModel.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "base/Error.h"
#include "config/Config.h"

namespace simulcap {

namespace {

/// @brief L*a*b* (CV_32FC3) of the 8-bit BGR image @p bgr.
cv::Mat labImage(const cv::Mat& bgr) {
  cv::Mat f, lab;
  bgr.convertTo(f, CV_32FC3, 1.0 / 255.0);
  cv::cvtColor(f, lab, cv::COLOR_BGR2Lab);
  return lab;
}

double mahalanobis(const ColorCluster& c, const Eigen::Vector3d& x) {
  const Eigen::Vector3d d = x - c.mean;
  return d.dot(c.inverse * d);
}

/// @brief The rg chromaticity (R, G over R + G + B) of an L*a*b* colour's sRGB: a shading
/// factor k scales R, G and B alike (k^gamma after the sRGB curve too), so skin lit otherwise
/// than the face and hands keeps it.
Eigen::Vector2d chromaticity(const Eigen::Vector3d& lab) {
  const cv::Mat one(1, 1, CV_32FC3, cv::Scalar(lab[0], lab[1], lab[2]));
  cv::Mat bgr;
  cv::cvtColor(one, bgr, cv::COLOR_Lab2BGR);
  const cv::Vec3f c = bgr.at<cv::Vec3f>(0, 0);
  const double sum = std::max(1e-6, static_cast<double>(c[0]) + c[1] + c[2]);
  return {c[2] / sum, c[1] / sum};
}

/// @brief Mean and covariance (plus @p floor on the diagonal) of @p samples' rows @p idx.
void meanAndCovariance(const std::vector<Eigen::Vector3d>& samples, const std::vector<int>& idx, double floor,
                       ColorCluster& c) {
  c.mean.setZero();
  for (int i : idx) c.mean += samples[i];
  c.mean /= static_cast<double>(idx.size());
  c.covariance.setZero();
  for (int i : idx) {
    const Eigen::Vector3d d = samples[i] - c.mean;
    c.covariance += d * d.transpose();
  }
  c.covariance /= static_cast<double>(idx.size());
  c.covariance.diagonal().array() += floor;
  c.inverse = c.covariance.inverse();
}

/// @brief The clusters of one label's samples (K-means, outliers dropped, refitted).
std::vector<ColorCluster> clustersOf(const std::vector<Eigen::Vector3d>& samples, const ColorModelParams& p,
                                     unsigned seed) {
  const int n = static_cast<int>(samples.size());
  const int K = std::min(p.clustersPerLabel, n);
  cv::Mat data(n, 3, CV_32F);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) data.at<float>(i, c) = static_cast<float>(samples[i][c]);
  cv::Mat assignment, centres;
  cv::theRNG().state = 0x5eedull + seed;  // kmeans++ draws from OpenCV's thread RNG
  cv::kmeans(data, K, assignment, cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3), 3,
             cv::KMEANS_PP_CENTERS, centres);
  std::vector<ColorCluster> out;
  for (int k = 0; k < K; ++k) {
    std::vector<int> members;
    for (int i = 0; i < n; ++i) {
      if (assignment.at<int>(i) == k) members.push_back(i);
    }
    if (static_cast<int>(members.size()) < std::max(4, static_cast<int>(p.minClusterShare * n))) continue;
    ColorCluster c;
    meanAndCovariance(samples, members, p.covarianceFloor, c);
    std::vector<int> inliers;  // outlier rejection, one pass
    for (int i : members) {
      if (mahalanobis(c, samples[i]) <= p.outlierChi2) inliers.push_back(i);
    }
    if (static_cast<int>(inliers.size()) < std::max(4, static_cast<int>(p.minClusterShare * n))) continue;
    meanAndCovariance(samples, inliers, p.covarianceFloor, c);
    c.weight = static_cast<double>(inliers.size()) / n;
    out.push_back(c);
  }
  return out;
}

Eigen::Vector3d dominantColour(const std::vector<ColorCluster>& clusters) {
  const ColorCluster* best = &clusters.front();
  for (const ColorCluster& c : clusters) {
    if (c.weight > best->weight) best = &c;
  }
  return best->mean;
}

}  // namespace

ColorModelParams ColorModelParams::fromConfig(const Config& c) {
  ColorModelParams p;
  p.clustersPerLabel = c.get<int>("parse.clusters_per_label");
  p.maxSamples = c.get<int>("parse.max_samples");
  p.outlierChi2 = c.get<double>("parse.outlier_chi2");
  p.minClusterShare = c.get<double>("parse.min_cluster_share");
  p.covarianceFloor = c.get<double>("parse.covariance_floor");
  p.minSamples = c.get<int>("parse.min_samples");
  p.maxConfusion = c.get<double>("parse.max_confusion");
  p.skinChromaticity = c.get<double>("parse.skin_chromaticity");
  if (p.clustersPerLabel < 1 || p.maxSamples < 1 || p.minSamples < 1) {
    throw UsageError("config: parse.clusters_per_label, parse.max_samples and parse.min_samples must be >= 1");
  }
  if (!(p.outlierChi2 > 0) || !(p.covarianceFloor > 0) || !(p.minClusterShare >= 0 && p.minClusterShare < 1) ||
      !(p.maxConfusion > 0 && p.maxConfusion <= 1) || !(p.skinChromaticity >= 0)) {
    throw UsageError("config: parse.outlier_chi2 and parse.covariance_floor must be > 0, parse.min_cluster_share "
                     "in [0, 1), parse.max_confusion in (0, 1], parse.skin_chromaticity >= 0");
  }
  return p;
}

Eigen::Vector3d labOfBgr(const cv::Vec3b& bgr) {
  const cv::Mat one(1, 1, CV_8UC3, cv::Scalar(bgr[0], bgr[1], bgr[2]));
  const cv::Vec3f lab = labImage(one).at<cv::Vec3f>(0, 0);
  return {lab[0], lab[1], lab[2]};
}

std::string hexOfLab(const Eigen::Vector3d& lab) {
  const cv::Mat one(1, 1, CV_32FC3, cv::Scalar(lab[0], lab[1], lab[2]));
  cv::Mat bgr;
  cv::cvtColor(one, bgr, cv::COLOR_Lab2BGR);
  const cv::Vec3f c = bgr.at<cv::Vec3f>(0, 0);
  auto byte = [](float v) { return static_cast<int>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); };
  char text[8];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", byte(c[2]), byte(c[1]), byte(c[0]));
  return text;
}

void GarmentColorModel::prepare() {
  for (auto& label : clusters_) {
    for (ColorCluster& c : label) {
      c.inverse = c.covariance.inverse();
      c.offset = std::log(c.covariance.determinant()) - 2.0 * std::log(std::max(c.weight, 1e-12));
    }
  }
}

GarmentColorModel GarmentColorModel::fit(const cv::Mat& bgr, const cv::Mat& prior, const ColorModelParams& p,
                                         unsigned seed) {
  if (bgr.type() != CV_8UC3 || prior.type() != CV_8UC1 || bgr.size() != prior.size()) {
    throw std::invalid_argument("GarmentColorModel::fit: colour CV_8UC3 and prior CV_8UC1 of one size");
  }
  const cv::Mat lab = labImage(bgr);
  std::array<std::vector<Eigen::Vector3d>, kGarmentLabelCount> samples;
  for (int l = 1; l < kGarmentLabelCount; ++l) {
    std::vector<cv::Point> where;
    for (int v = 0; v < prior.rows; ++v)
      for (int u = 0; u < prior.cols; ++u)
        if (prior.at<std::uint8_t>(v, u) == l) where.emplace_back(u, v);
    if (static_cast<int>(where.size()) < p.minSamples) {
      throw std::runtime_error(std::string("the ") + kGarmentLabelNames[l] + " region of the first frame's prior has " +
                               std::to_string(where.size()) + " pixels (at least " + std::to_string(p.minSamples) +
                               " needed): no person in view, or the body fit is off");
    }
    const double stride = std::max(1.0, static_cast<double>(where.size()) / p.maxSamples);
    for (double i = 0; i < where.size(); i += stride) {
      const cv::Vec3f c = lab.at<cv::Vec3f>(where[static_cast<std::size_t>(i)]);
      samples[l].emplace_back(c[0], c[1], c[2]);
    }
  }
  GarmentColorModel model;
  model.clusters_[kLabelSkin] = clustersOf(samples[kLabelSkin], p, seed + kLabelSkin);
  for (int l : {kLabelUpper, kLabelLower}) {
    std::vector<ColorCluster> all = clustersOf(samples[l], p, seed + l);
    for (const ColorCluster& c : all) {  // skin inside a garment's region: not the garment
      double toSkin = std::numeric_limits<double>::infinity();
      for (const ColorCluster& sk : model.clusters_[kLabelSkin]) {
        toSkin = std::min(toSkin, (chromaticity(c.mean) - chromaticity(sk.mean)).norm());
      }
      if (!(toSkin < p.skinChromaticity)) model.clusters_[l].push_back(c);
    }
  }
  for (int l = 1; l < kGarmentLabelCount; ++l) {
    if (model.clusters_[l].empty()) {
      throw std::runtime_error(std::string("no colour cluster of ") + kGarmentLabelNames[l] +
                               " is left apart from the skin's colour");
    }
    double total = 0;
    for (const ColorCluster& c : model.clusters_[l]) total += c.weight;
    for (ColorCluster& c : model.clusters_[l]) c.weight /= total;
  }
  model.prepare();
  // Separability: the share of each label's samples that its kept clusters hold (within the
  // outlier radius; not the skin a shorts' thigh region shows) which the model gives
  // another label.
  for (int l = 1; l < kGarmentLabelCount; ++l) {
    std::array<int, kGarmentLabelCount> to{};
    int held = 0;
    for (const Eigen::Vector3d& x : samples[l]) {
      bool own = false;
      for (const ColorCluster& c : model.clusters_[l]) own |= mahalanobis(c, x) <= p.outlierChi2;
      if (!own) continue;
      ++held;
      ++to[model.labelOf(x)];
    }
    for (int m = 1; m < kGarmentLabelCount; ++m) {
      if (m == l || to[m] <= p.maxConfusion * held) continue;
      throw std::runtime_error(std::string("the colours of ") + kGarmentLabelNames[l] + " (" +
                               hexOfLab(dominantColour(model.clusters_[l])) + ") and " + kGarmentLabelNames[m] +
                               " (" + hexOfLab(dominantColour(model.clusters_[m])) + ") are too close to separate: " +
                               std::to_string(100 * to[m] / std::max(held, 1)) + " % of the " +
                               kGarmentLabelNames[l] + " colours look like " + kGarmentLabelNames[m]);
    }
  }
  return model;
}

int GarmentColorModel::labelOf(const Eigen::Vector3d& x) const {
  int best = kLabelUpper;
  double bestD = std::numeric_limits<double>::infinity();
  for (int l = 1; l < kGarmentLabelCount; ++l) {
    for (const ColorCluster& c : clusters_[l]) {
      const double d = mahalanobis(c, x) + c.offset;
      if (d < bestD) bestD = d, best = l;
    }
  }
  return best;
}

cv::Mat GarmentColorModel::classify(const cv::Mat& bgr, const cv::Mat& mask) const {
  if (bgr.type() != CV_8UC3 || mask.type() != CV_8UC1 || bgr.size() != mask.size()) {
    throw std::invalid_argument("GarmentColorModel::classify: colour CV_8UC3 and mask CV_8UC1 of one size");
  }
  cv::Mat labels(bgr.size(), CV_8UC1, cv::Scalar(0));
  const cv::Rect box = cv::boundingRect(mask);
  if (box.area() == 0) return labels;
  const cv::Mat lab = labImage(bgr(box));  // only the person's box: the conversion dominates
  const cv::Mat m = mask(box);
  cv::Mat out = labels(box);
  cv::parallel_for_(cv::Range(0, box.height), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      for (int u = 0; u < box.width; ++u) {
        if (!m.at<std::uint8_t>(v, u)) continue;
        const cv::Vec3f c = lab.at<cv::Vec3f>(v, u);
        out.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(labelOf(Eigen::Vector3d(c[0], c[1], c[2])));
      }
    }
  });
  return labels;
}

OrderedJson GarmentColorModel::toJson() const {
  OrderedJson j;
  j["format"] = "simulcap-garment-colors";
  j["version"] = 1;
  j["color_space"] = "CIE L*a*b* of the 8-bit BGR colour scaled to [0, 1] (OpenCV COLOR_BGR2Lab, float: L 0-100)";
  j["rule"] = "a pixel takes the label of the cluster minimising (x - mean)^T covariance^-1 (x - mean) + "
              "ln det covariance - 2 ln weight";
  j["labels"] = OrderedJson::object();
  for (int l = 1; l < kGarmentLabelCount; ++l) {
    OrderedJson list = OrderedJson::array();
    for (const ColorCluster& c : clusters_[l]) {
      OrderedJson cj;
      cj["mean"] = {c.mean[0], c.mean[1], c.mean[2]};
      cj["covariance"] = OrderedJson::array();
      for (int r = 0; r < 3; ++r) cj["covariance"].push_back({c.covariance(r, 0), c.covariance(r, 1), c.covariance(r, 2)});
      cj["weight"] = c.weight;
      cj["srgb"] = hexOfLab(c.mean);
      list.push_back(cj);
    }
    OrderedJson lj;
    lj["value"] = l;
    lj["clusters"] = list;
    j["labels"][kGarmentLabelNames[l]] = lj;
  }
  return j;
}

GarmentColorModel GarmentColorModel::fromJson(const OrderedJson& j, const std::string& where) {
  GarmentColorModel model;
  auto bad = [&](const std::string& what) { return std::runtime_error(where + ": " + what); };
  if (!j.is_object() || !j.contains("labels") || !j["labels"].is_object()) throw bad("no \"labels\" object");
  for (int l = 1; l < kGarmentLabelCount; ++l) {
    const char* name = kGarmentLabelNames[l];
    if (!j["labels"].contains(name)) throw bad(std::string("no label \"") + name + "\"");
    const OrderedJson& lj = j["labels"][name];
    if (!lj.contains("clusters") || !lj["clusters"].is_array() || lj["clusters"].empty()) {
      throw bad(std::string(name) + ": no clusters");
    }
    for (const OrderedJson& cj : lj["clusters"]) {
      ColorCluster c;
      try {
        const auto mean = cj.at("mean").get<std::vector<double>>();
        const auto cov = cj.at("covariance").get<std::vector<std::vector<double>>>();
        if (mean.size() != 3 || cov.size() != 3) throw bad(std::string(name) + ": a cluster is not 3-D");
        for (int r = 0; r < 3; ++r) {
          if (cov[r].size() != 3) throw bad(std::string(name) + ": a covariance row is not 3 numbers");
          c.mean[r] = mean[r];
          for (int k = 0; k < 3; ++k) c.covariance(r, k) = cov[r][k];
        }
        c.weight = cj.at("weight").get<double>();
      } catch (const nlohmann::json::exception& e) {
        throw bad(std::string(name) + ": " + e.what());
      }
      if (!c.mean.allFinite() || !c.covariance.allFinite() || !(c.weight > 0) || !(c.covariance.determinant() > 0)) {
        throw bad(std::string(name) + ": a cluster with a non-finite or singular value");
      }
      model.clusters_[l].push_back(c);
    }
  }
  model.prepare();
  return model;
}

}  // namespace simulcap
