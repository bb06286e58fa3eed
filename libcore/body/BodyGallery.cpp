#include "body/BodyGallery.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <opencv2/core.hpp>

#include "body/BodyMesh.h"
#include "render/MeshPreview.h"

namespace simulcap {

namespace {

const cv::Vec3b kBackground(40, 40, 40);  // renderMeshPreview's

/// Each view of a preview sheet cropped to the content of all views (plus a margin),
/// side by side.
cv::Mat cropToContent(const cv::Mat& sheet, int views) {
  const int w = sheet.cols / views;
  int x0 = w, y0 = sheet.rows, x1 = -1, y1 = -1;
  for (int y = 0; y < sheet.rows; ++y) {
    for (int x = 0; x < sheet.cols; ++x) {
      if (sheet.at<cv::Vec3b>(y, x) != kBackground) {
        const int u = x % w;
        x0 = std::min(x0, u), x1 = std::max(x1, u), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    }
  }
  if (x1 < 0) return sheet;
  const int m = 6;
  x0 = std::max(0, x0 - m), y0 = std::max(0, y0 - m);
  x1 = std::min(w - 1, x1 + m), y1 = std::min(sheet.rows - 1, y1 + m);
  std::vector<cv::Mat> tiles;
  for (int v = 0; v < views; ++v) tiles.push_back(sheet(cv::Rect(v * w + x0, y0, x1 - x0 + 1, y1 - y0 + 1)));
  cv::Mat out;
  cv::hconcat(tiles, out);
  return out;
}

/// The posed body in the preview's camera frame; part colours (the right side darker, so
/// that left and right are told apart) or none (the preview's plain shading).
TriMesh previewBody(const BodyModel& m, const BodyPose& pose, const Eigen::VectorXd& beta,
                    bool parts) {
  TriMesh body = posedBodyMesh(m, pose, beta);
  if (parts) {
    for (int i = 0; i < m.vertexCount(); ++i) {
      if (body.vertices[i].x() < 0.0f) {
        for (int c = 0; c < 3; ++c) body.colors[i][c] = static_cast<std::uint8_t>(0.8f * body.colors[i][c]);
      }
    }
  } else {
    body.colors.clear();
  }
  return bodyToCameraFrame(body);
}

cv::Mat render(const TriMesh& mesh) {
  MeshPreviewOptions opt;
  opt.views = 4;
  opt.width = 480;
  opt.height = 480;
  return cropToContent(renderMeshPreview({&mesh}, opt), opt.views);
}

std::string coefficientName(const BodyModel& m, int c) {
  return c < static_cast<int>(m.shapeNames.size()) && !m.shapeNames[c].empty()
             ? m.shapeNames[c]
             : "shape" + std::to_string(c);
}

const char* const kWeightJoints[] = {"pelvis",        "spine1",   "spine2",    "spine3",
                                     "left_collar",   "left_shoulder", "left_hip", "neck",
                                     "left_knee",     "left_elbow"};

/// A close-up: the faces inside a box (body frame) of the posed mean body.
struct Closeup {
  const char* name;
  Eigen::AlignedBox3f box;
  BodyPose pose;
  bool parts;
};

std::vector<Closeup> closeups() {
  using V = Eigen::Vector3f;
  return {{"closeup_head", {V(-0.2f, 1.35f, -0.2f), V(0.2f, 1.8f, 0.2f)}, BodyPose(), true},
          {"closeup_hand", {V(0.55f, 1.2f, -0.2f), V(1.0f, 1.6f, 0.2f)}, BodyPose(), true},
          {"closeup_crotch", {V(-0.25f, 0.55f, -0.3f), V(0.25f, 1.1f, 0.3f)}, BodyPose(), true},
          {"closeup_shoulder", {V(-0.05f, 1.15f, -0.3f), V(0.4f, 1.6f, 0.3f)}, BodyPose(), true},
          {"closeup_feet", {V(-0.3f, -0.1f, -0.3f), V(0.3f, 0.3f, 0.3f)}, BodyPose(), true},
          {"closeup_apose_front", {V(-0.3f, 1.1f, -0.3f), V(0.3f, 1.5f, 0.3f)}, aPose(), false},
          {"closeup_tpose_chest", {V(-0.5f, 1.0f, -0.3f), V(0.5f, 1.6f, 0.3f)}, BodyPose(), false},
          {"closeup_apose_chest", {V(-0.5f, 1.0f, -0.3f), V(0.5f, 1.6f, 0.3f)}, aPose(), false},
          {"closeup_walk_hips", {V(-0.4f, 0.5f, -0.4f), V(0.4f, 1.3f, 0.4f)}, galleryWalkPose(),
           true}};
}

}  // namespace

BodyPose galleryWalkPose() {
  BodyPose p;
  p.rotations[kLeftHip] = Eigen::Vector3d(-0.45, 0, 0);
  p.rotations[kLeftKnee] = Eigen::Vector3d(0.25, 0, 0);
  p.rotations[kRightHip] = Eigen::Vector3d(0.3, 0, 0);
  p.rotations[kRightKnee] = Eigen::Vector3d(0.7, 0, 0);
  p.rotations[kRightAnkle] = Eigen::Vector3d(-0.2, 0, 0);
  p.rotations[kLeftShoulder] = Eigen::Vector3d(0.35, 0, -1.2);
  p.rotations[kRightShoulder] = Eigen::Vector3d(-0.35, 0, 1.2);
  p.rotations[kLeftElbow] = Eigen::Vector3d(0, 0.6, 0);
  p.rotations[kRightElbow] = Eigen::Vector3d(0, -0.3, 0);
  p.rotations[kSpine2] = Eigen::Vector3d(0, 0.15, 0);
  p.rotations[kNeck] = Eigen::Vector3d(0.1, -0.2, 0);
  return p;
}

std::vector<std::string> bodyGalleryNames(const BodyModel& m) {
  std::vector<std::string> out = {"mean_tpose", "mean_parts", "mean_apose", "mean_walk"};
  for (int c = 0; c < m.shapeCount(); ++c) {
    out.push_back(coefficientName(m, c) + "_plus2");
    out.push_back(coefficientName(m, c) + "_minus2");
  }
  for (const char* j : kWeightJoints) out.push_back(std::string("weights_") + j);
  for (const Closeup& c : closeups()) out.push_back(c.name);
  return out;
}

void bodyGallery(const BodyModel& m,
                 const std::function<void(const std::string&, const cv::Mat&)>& sink) {
  const Eigen::VectorXd mean = Eigen::VectorXd::Zero(m.shapeCount());
  sink("mean_tpose", render(previewBody(m, BodyPose(), mean, false)));
  sink("mean_parts", render(previewBody(m, BodyPose(), mean, true)));
  sink("mean_apose", render(previewBody(m, aPose(), mean, false)));
  sink("mean_walk", render(previewBody(m, galleryWalkPose(), mean, false)));
  for (int c = 0; c < m.shapeCount(); ++c) {
    for (double sd : {2.0, -2.0}) {
      Eigen::VectorXd beta = mean;
      beta[c] = sd;
      sink(coefficientName(m, c) + (sd > 0 ? "_plus2" : "_minus2"),
           render(previewBody(m, aPose(), beta, false)));
    }
  }
  // Skinning weights of a joint: red = 0.25 and more, blue = 0 (small weights show).
  for (const char* name : kWeightJoints) {
    const int joint = jointIndex(name);
    TriMesh mesh = previewBody(m, BodyPose(), mean, false);
    for (int i = 0; i < m.vertexCount(); ++i) {
      float w = 0.0f;
      for (int s = 0; s < kMaxInfluences; ++s) w += m.skinJoints[i][s] == joint ? m.skinWeights[i][s] : 0.0f;
      w = std::min(1.0f, 4.0f * w);
      mesh.colors.emplace_back(static_cast<std::uint8_t>(40 + 215 * w), 60,
                               static_cast<std::uint8_t>(255 - 215 * w));
    }
    sink(std::string("weights_") + name, render(mesh));
  }
  for (const Closeup& c : closeups()) {
    const TriMesh bodyFrame = posedBodyMesh(m, c.pose, mean);
    TriMesh mesh = previewBody(m, c.pose, mean, c.parts);
    std::vector<Vec3i> inside;
    for (const Vec3i& f : m.faces) {
      if (c.box.contains(bodyFrame.vertices[f[0]]) && c.box.contains(bodyFrame.vertices[f[1]]) &&
          c.box.contains(bodyFrame.vertices[f[2]])) {
        inside.push_back(f);
      }
    }
    if (inside.empty()) {
      sink(c.name, render(TriMesh()));
      continue;
    }
    // Unreferenced vertices collapse onto a used one so that they do not widen the frame.
    std::vector<char> used(mesh.vertices.size(), 0);
    for (const Vec3i& f : inside) used[f[0]] = used[f[1]] = used[f[2]] = 1;
    const Vec3f anchor = mesh.vertices[inside.front()[0]];
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      if (!used[i]) mesh.vertices[i] = anchor;
    }
    mesh.faces = std::move(inside);
    sink(c.name, render(mesh));
  }
}

}  // namespace simulcap
