// Speed of the per-frame garment labelling (libcore/parse) on a 640x480 frame: a person-sized
// 200 x 400 region (upper red, lower blue, a skin head and hands, shading top to bottom,
// 8-bit noise) classified by the colour model and cleaned by the majority filter. The goal
// (issue 14): at least 200 frames per second on 2 cores.

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>
#include <random>

#include "parse/ColorModel.h"
#include "parse/GarmentLabels.h"

namespace {

using namespace simulcap;

struct Frame {
  cv::Mat color{480, 640, CV_8UC3, cv::Scalar(60, 60, 60)};
  cv::Mat mask{480, 640, CV_8UC1, cv::Scalar(0)};
  cv::Mat prior{480, 640, CV_8UC1, cv::Scalar(0)};
  GarmentColorModel model;

  Frame() {
    std::mt19937 rng(5);
    std::normal_distribution<double> noise(0.0, 3.0);
    const cv::Rect person(220, 40, 200, 400);
    mask(person).setTo(255);
    prior(person).setTo(kLabelUndecided);
    for (int v = person.y; v < person.br().y; ++v) {
      for (int u = person.x; u < person.br().x; ++u) {
        cv::Vec3d bgr = v < 90 || (v > 200 && v < 230 && (u < 240 || u > 400)) ? cv::Vec3d(140, 170, 225)
                        : v < 240                                               ? cv::Vec3d(30, 40, 200)
                                                                                : cv::Vec3d(170, 60, 30);
        const double shade = 0.6 + 0.4 * (v - person.y) / person.height;
        for (int c = 0; c < 3; ++c) color.at<cv::Vec3b>(v, u)[c] = cv::saturate_cast<uchar>(shade * bgr[c] + noise(rng));
      }
    }
    prior(cv::Rect(260, 100, 120, 90)).setTo(kLabelUpper);
    prior(cv::Rect(260, 260, 120, 150)).setTo(kLabelLower);
    prior(cv::Rect(280, 45, 80, 40)).setTo(kLabelSkin);
    model = GarmentColorModel::fit(color, prior, ColorModelParams{}, 1);
  }
};

void BM_ParseFrame_ClassifyAndCleanUp(benchmark::State& state) {
  const Frame f;
  for (auto _ : state) {
    benchmark::DoNotOptimize(majorityFilter(f.model.classify(f.color, f.mask), f.mask, 2).data);
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ParseFrame_ClassifyAndCleanUp)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ParseFirstFrame_ColorModel(benchmark::State& state) {
  const Frame f;
  for (auto _ : state) benchmark::DoNotOptimize(GarmentColorModel::fit(f.color, f.prior, ColorModelParams{}, 1));
}
BENCHMARK(BM_ParseFirstFrame_ColorModel)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
