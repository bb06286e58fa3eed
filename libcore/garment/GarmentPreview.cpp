#include "garment/GarmentPreview.h"

#include <utility>

#include "body/BodyMesh.h"
#include "garment/Garment.h"

namespace simulcap {

cv::Mat garmentSetsPicture(const BodyModel& body) {
  TriMesh rest;
  rest.vertices = restBodyVertices(body, {});
  rest.faces = body.faces;
  std::vector<TriMesh> rows;
  for (auto [upper, lower] : {std::pair{GarmentType::kTShirt, GarmentType::kTrousers},
                              std::pair{GarmentType::kLongSleeve, GarmentType::kSkirt},
                              std::pair{GarmentType::kLongSleeve, GarmentType::kShorts}}) {
    TriMesh m = rest;
    m.colors.assign(m.vertexCount(), Rgb8(200, 170, 150));
    const Rgb8 colour[2] = {Rgb8(60, 110, 200), Rgb8(70, 160, 80)};
    int k = 0;
    for (GarmentType t : {upper, lower}) {
      TriMesh g = makeGarment(body, {}, t);
      g.colors.assign(g.vertexCount(), colour[k++]);
      appendMesh(m, g);
    }
    computeVertexNormals(m);
    rows.push_back(std::move(m));
  }
  return bodyTurntable(rows, 4);
}

}  // namespace simulcap
