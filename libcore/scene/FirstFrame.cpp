#include "scene/FirstFrame.h"

#include <stdexcept>

#include "base/Error.h"

namespace simulcap {

WorldFrame findWorldFrame(const cv::Mat& depthM, const PinholeCamera& camera, const FloorParams& floorParams,
                          const PersonMaskParams& maskParams, int frame, const std::filesystem::path& depthFile) {
  FloorFit fit;
  Eigen::Vector3d subject;
  try {
    fit = detectFloor(depthM, camera, floorParams);
    const PersonMask person = personMask(depthM, camera, fit.plane, maskParams);
    subject = personCentroid(depthM, person.mask, camera);
  } catch (const std::runtime_error& e) {
    throw InputError(depthFile, e.what());
  }
  WorldFrame world = worldFrameFromFloor(fit.plane, subject);
  world.inliers = fit.inliers;
  world.rmsM = fit.rmsM;
  world.sourceFrame = frame;
  return world;
}

}  // namespace simulcap
