#include "body/BoundSurface.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "body/BodyModelIO.h"

namespace simulcap {

namespace {

[[noreturn]] void fail(const std::string& problem) {
  throw std::invalid_argument("BoundSurface::prepare: " + problem);
}

[[noreturn]] void failAt(std::size_t vertex, const std::string& problem) {
  fail("vertex " + std::to_string(vertex) + ": " + problem);
}

std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.6g", x);
  return buf;
}

}  // namespace

BoundSurface BoundSurface::prepare(const std::vector<double>& restVertices,
                                   const std::vector<std::uint8_t>& joints,
                                   const std::vector<double>& weights) {
  if (restVertices.size() % 3 != 0) {
    fail(std::to_string(restVertices.size()) + " rest coordinates, not a multiple of 3");
  }
  const std::size_t n = restVertices.size() / 3;
  if (joints.size() != kMaxInfluences * n || weights.size() != kMaxInfluences * n) {
    fail("influence joints/weights " + std::to_string(joints.size()) + "/" +
         std::to_string(weights.size()) + " for " + std::to_string(n) + " vertices, expected " +
         std::to_string(kMaxInfluences * n));
  }
  BoundSurface b;
  b.vertexCount = static_cast<int>(n);
  b.restVertices = restVertices;
  b.chainOffsets.assign(1, 0);
  b.influenceCount.reserve(n);
  b.influenceJoints.reserve(kMaxInfluences * n);
  b.influenceWeights.reserve(kMaxInfluences * n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int r = 0; r < 3; ++r) {
      if (!std::isfinite(restVertices[3 * i + r])) failAt(i, "rest position is not finite");
    }
    std::array<int, kMaxInfluences> js;
    std::array<double, kMaxInfluences> ws;
    double sum = 0.0;
    for (int s = 0; s < kMaxInfluences; ++s) {
      js[s] = joints[kMaxInfluences * i + s];
      ws[s] = weights[kMaxInfluences * i + s];
      const std::string slot = " (slot " + std::to_string(s) + ")";
      if (js[s] >= kJointCount) {
        failAt(i, "influence joint " + std::to_string(js[s]) + " of " +
                      std::to_string(kJointCount) + slot);
      }
      if (!std::isfinite(ws[s])) failAt(i, "influence weight is not finite" + slot);
      if (ws[s] < 0.0) failAt(i, "negative influence weight " + number(ws[s]) + slot);
      sum += ws[s];
    }
    if (std::abs(sum - 1.0) > kBodyWeightSumTolerance) {
      failAt(i, "influence weights sum to " + number(sum));
    }
    b.appendPoint(js, ws);
  }
  return b;
}

BoundSurface BoundSurface::prepare(const std::vector<Eigen::Vector3d>& restVertices,
                                   const std::vector<std::uint8_t>& joints,
                                   const std::vector<double>& weights) {
  std::vector<double> flat(3 * restVertices.size());
  for (std::size_t i = 0; i < restVertices.size(); ++i) {
    for (int r = 0; r < 3; ++r) flat[3 * i + r] = restVertices[i][r];
  }
  return prepare(flat, joints, weights);
}

void BoundSurfaceWorkspace::resize(const BoundSurface& surface, int shapeCount) {
  if (shapeCount < 0) throw std::invalid_argument("BoundSurfaceWorkspace: negative shape count");
  resizeResults(surface.vertexCount, surface.chainEntryCount(), shapeCount);
}

void poseBoundSurface(const SkinningModel& model, const SkinningWorkspace& ws,
                      const BoundSurface& surface, BoundSurfaceWorkspace& out,
                      unsigned outputs) {
  const char* who = "poseBoundSurface: ";  // messages are built only when throwing
  if (!ws.posed || ws.shapeCount != model.shapeCount ||
      ws.skinTransforms.size() != 12 * static_cast<std::size_t>(kJointCount)) {
    throw std::invalid_argument(std::string(who) + "the workspace holds no skinBody pose of this model");
  }
  const std::size_t n = surface.vertexCount;
  if (out.shapeCount != model.shapeCount || out.vertices.size() != 3 * n ||
      out.rotationLevers.size() != 3 * static_cast<std::size_t>(surface.chainEntryCount()) ||
      out.shapeJacobian.size() != 3 * n * static_cast<std::size_t>(model.shapeCount) ||
      surface.influenceCount.size() != n || surface.restVertices.size() != 3 * n) {
    throw std::invalid_argument(std::string(who) + "output not resized for this surface and " +
                                std::to_string(model.shapeCount) + " shape coefficients");
  }
  if ((outputs & kSkinShapeJacobian) && !(ws.computed & kSkinShapeJacobian)) {
    throw std::invalid_argument(std::string(who) +
                                "the shape Jacobian needs skinBody with kSkinShapeJacobian "
                                "(its last call did not compute the joint shape terms)");
  }
  skinning_detail::skinPoints(surface, surface.restVertices.data(), nullptr, ws, outputs, out);
}

void denseBoundVertexJacobian(
    const BoundSurface& surface, const BoundSurfaceWorkspace& out, int i,
    Eigen::Ref<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> jac) {
  skinning_detail::denseJacobian(surface, out, i, jac, "denseBoundVertexJacobian");
}

}  // namespace simulcap
