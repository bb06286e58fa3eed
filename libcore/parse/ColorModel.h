#pragma once
/// @file ColorModel.h
/// @brief The garment colour model of paper Sec. 3: colour clusters per label estimated on
/// the first frame by K-means inside the prior's firm regions, then every frame classified
/// by colour alone inside the person mask.
///
/// Colours in CIE L*a*b* (OpenCV's float conversion of the 8-bit BGR image scaled to [0, 1]:
/// L in [0, 100], a and b about [-127, 127]); shading moves L, the garments differ in a, b.
/// Per label: K clusters of OpenCV's kmeans (k-means++ seeded from the model's seed), then
/// outlier rejection (samples beyond the chi-square 99 % Mahalanobis radius of their
/// cluster, 11.34 for 3 dof, are dropped and each cluster's mean and covariance refitted),
/// clusters holding less than minClusterShare of the label's samples dropped. A cluster of
/// a garment label whose rg chromaticity (R, G over R + G + B of its sRGB mean: shading
/// scales the three alike) lies within skinChromaticity of a skin cluster's is dropped too:
/// skin inside a garment's firm region (a neckline, the bare part of a thigh below shorts).
/// A pixel takes the label of its nearest cluster by
///   d = (x - mu)^T S^-1 (x - mu) + ln det S - 2 ln w     (w: the cluster's share)
/// (the Gaussian mixture's maximum component).

#include <array>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "base/Json.h"
#include "parse/GarmentLabels.h"

namespace simulcap {

class Config;

struct ColorModelParams {
  int clustersPerLabel = 3;       ///< K of each label's K-means
  int maxSamples = 20000;         ///< per label: an even subsample of its firm pixels
  double outlierChi2 = 11.34;     ///< chi-square 99 %, 3 dof
  double minClusterShare = 0.02;  ///< smaller clusters are dropped
  double covarianceFloor = 1.0;   ///< added to each variance (Lab units^2)
  int minSamples = 50;            ///< a firm region with fewer pixels: bad input
  /// Garment labels are separable when at most this share of a label's firm pixels take
  /// another label (else the colours are too close: bad input naming them).
  double maxConfusion = 0.25;
  /// A garment cluster this close to a skin cluster in rg chromaticity is skin.
  double skinChromaticity = 0.03;

  static ColorModelParams fromConfig(const Config& config);
};

struct ColorCluster {
  Eigen::Vector3d mean;        ///< L*a*b*
  Eigen::Matrix3d covariance;
  double weight = 0;           ///< share of the label's samples
  // Derived (prepare()):
  Eigen::Matrix3d inverse;
  double offset = 0;           ///< ln det S - 2 ln w
};

class GarmentColorModel {
 public:
  /// @brief Fits the clusters of labels 1..3 from @p bgr (CV_8UC3) where @p prior (firmPrior)
  /// holds them, seeded by @p seed. Throws std::runtime_error naming the label when a firm
  /// region is too small, and when two labels' colours are too close to separate (naming
  /// both colours as hex sRGB).
  static GarmentColorModel fit(const cv::Mat& bgr, const cv::Mat& prior, const ColorModelParams& params,
                               unsigned seed);
  /// @brief The label image (CV_8UC1) of @p bgr inside @p mask (0 outside).
  cv::Mat classify(const cv::Mat& bgr, const cv::Mat& mask) const;
  /// @brief The label (1..3) of one L*a*b* colour.
  int labelOf(const Eigen::Vector3d& lab) const;

  const std::vector<ColorCluster>& clusters(int label) const { return clusters_[label]; }
  /// @brief colors.json: the colour space, the rule and each label's clusters.
  OrderedJson toJson() const;
  static GarmentColorModel fromJson(const OrderedJson& json, const std::string& where);

 private:
  void prepare();
  std::array<std::vector<ColorCluster>, kGarmentLabelCount> clusters_;
};

/// @brief L*a*b* of one 8-bit BGR pixel (the conversion classify() uses).
Eigen::Vector3d labOfBgr(const cv::Vec3b& bgr);
/// @brief "#rrggbb" (sRGB, 8 bit) of an L*a*b* colour.
std::string hexOfLab(const Eigen::Vector3d& lab);

}  // namespace simulcap
