#include "body/BodyMesh.h"

#include <cmath>
#include <opencv2/core.hpp>

#include "body/Skinning.h"
#include "render/MeshPreview.h"

namespace simulcap {

Rgb8 bodyPartColor(BodyPart part) {
  static const Rgb8 kColors[] = {
      {230, 200, 170}, {220, 185, 155}, {200, 80, 70},   {210, 120, 90},  {210, 120, 90},
      {225, 160, 120}, {225, 160, 120}, {235, 205, 175}, {235, 205, 175}, {70, 90, 190},
      {90, 120, 200},  {90, 120, 200},  {120, 150, 210}, {120, 150, 210}, {80, 80, 80},
      {80, 80, 80}};
  const int i = static_cast<int>(part);
  return i >= 0 && i < static_cast<int>(BodyPart::kCount) ? kColors[i] : Rgb8(255, 0, 255);
}

TriMesh posedBodyMesh(const BodyModel& model, const BodyPose& pose, const Eigen::VectorXd& beta) {
  const SkinningModel skin = SkinningModel::prepare(model);
  SkinningWorkspace ws(skin);
  skinBody(skin, pose, beta, ws);
  TriMesh m;
  m.faces = model.faces;
  m.vertices.resize(model.vertexCount());
  m.colors.resize(model.vertexCount());
  for (int i = 0; i < model.vertexCount(); ++i) {
    m.vertices[i] = ws.vertex(i).cast<float>();
    m.colors[i] = bodyPartColor(model.partLabels[i]);
  }
  computeVertexNormals(m);
  return m;
}

TriMesh bodyToCameraFrame(const TriMesh& in) {
  TriMesh out = in;
  for (Vec3f& v : out.vertices) v = Vec3f(v.x(), -v.y(), -v.z());
  for (Vec3f& n : out.normals) n = Vec3f(n.x(), -n.y(), -n.z());
  return out;
}

BodyPose aPose(double degrees) {
  BodyPose p;
  const double a = degrees * M_PI / 180.0;
  p.rotations[kLeftShoulder] = Eigen::Vector3d(0, 0, -a);  // +x arm down towards -y
  p.rotations[kRightShoulder] = Eigen::Vector3d(0, 0, a);
  return p;
}

cv::Mat bodyTurntable(const std::vector<TriMesh>& meshes, int views) {
  std::vector<TriMesh> cams;
  MeshPreviewOptions options;
  options.views = views;
  options.width = 300;
  options.height = 400;
  options.frameMin = Vec3f::Constant(INFINITY);
  options.frameMax = Vec3f::Constant(-INFINITY);
  for (const TriMesh& m : meshes) {
    cams.push_back(bodyToCameraFrame(m));
    for (const Vec3f& v : cams.back().vertices) {
      options.frameMin = options.frameMin.cwiseMin(v);
      options.frameMax = options.frameMax.cwiseMax(v);
    }
  }
  std::vector<cv::Mat> rows;
  for (const TriMesh& cam : cams) rows.push_back(renderMeshPreview({&cam}, options));
  cv::Mat out;
  if (!rows.empty()) cv::vconcat(rows, out);
  return out;
}

}  // namespace simulcap
