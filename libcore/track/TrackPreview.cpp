#include "track/TrackPreview.h"

#include <opencv2/imgproc.hpp>

#include "image/Colorize.h"
#include "render/Rasterizer.h"

namespace simulcap {

cv::Mat trackPreview(const cv::Mat& depthM, const PinholeCamera& camera,
                     const Eigen::Matrix4d& worldToMain, const TriMesh& worldBody) {
  cv::Mat image = colorizeDepth(depthM);
  Rasterizer raster(camera);
  const RasterBuffers& b = raster.render(transformMesh(worldBody, worldToMain.cast<float>()));
  cv::Mat mask(depthM.size(), CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < mask.rows; ++v)
    for (int u = 0; u < mask.cols; ++u) mask.at<std::uint8_t>(v, u) = b.face_id[b.index(u, v)] >= 0 ? 255 : 0;
  cv::Mat tint(image.size(), image.type(), cv::Scalar(255, 60, 160)), tinted;  // BGR violet
  cv::addWeighted(image, 0.5, tint, 0.5, 0.0, tinted);
  tinted.copyTo(image, mask);
  cv::Mat eroded;
  cv::erode(mask, eroded, cv::Mat());
  image.setTo(cv::Scalar(255, 255, 255), mask & ~eroded);
  return image;
}

}  // namespace simulcap
