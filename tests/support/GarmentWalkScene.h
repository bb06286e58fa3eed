#pragma once
// The scene of the cloth frame benchmarks (bench_cloth_garments, bench_cloth_ccd): a
// T-shirt plus trousers at 2 cm made on the default body, the body posed through CMU clip
// 02_01 (retargeted at 30 fps), and the garments skinned to the walk's first pose. Built
// once per process (untimed).

#include <filesystem>
#include <vector>

#include "body/DefaultBody.h"
#include "body/Retarget.h"
#include "body/Skinning.h"
#include "cloth/BodyCollision.h"
#include "cloth/ClothParams.h"
#include "cloth/ClothSolver.h"
#include "garment/Garment.h"
#include "garment/GarmentDressing.h"

namespace simulcap::bench {

/// Frames one benchmark run simulates: the 86 frames of the walk at 30 fps forward and back
/// once (a fixed count, so that two runs time the same frames and compare).
inline constexpr int kWalkFramesThereAndBack = 170;

struct GarmentWalkScene {
  BodyModel body;
  TriMesh garments;                            ///< T-shirt + trousers, rest pose
  int shirtVertices = 0;                       ///< the first ones
  std::vector<std::vector<Vec3f>> bodyFrames;  ///< posed body per frame
  std::vector<Vec3f> dressed;                  ///< the garments skinned to frame 0
};

inline const GarmentWalkScene& garmentWalkScene() {
  static const GarmentWalkScene s = [] {
    GarmentWalkScene sc;
    sc.body = makeDefaultBody();
    const Eigen::VectorXd beta = Eigen::VectorXd::Zero(sc.body.shapeCount());
    appendMesh(sc.garments, makeGarment(sc.body, beta, GarmentType::kTShirt));
    sc.shirtVertices = static_cast<int>(sc.garments.vertices.size());
    appendMesh(sc.garments, makeGarment(sc.body, beta, GarmentType::kTrousers));
    RetargetOptions options;
    options.targetFps = 30;
    options.restFloorY = 0.0;
    const PoseSequence walk = importBvh(std::filesystem::path(SIMULCAP_CMU_DIR) / "02_01.bvh",
                                        defaultBodyGeneratorJoints(), options);
    const SkinningModel skin = SkinningModel::prepare(sc.body);
    SkinningWorkspace ws(skin);
    for (const BodyPose& pose : walk.frames) {
      skinBody(skin, pose, beta, ws);
      std::vector<Vec3f> b(sc.body.vertexCount());
      for (int v = 0; v < sc.body.vertexCount(); ++v) b[v] = ws.vertex(v).cast<float>();
      sc.bodyFrames.push_back(std::move(b));
    }
    const GarmentBinding binding = bindGarmentToBody(sc.body, beta, sc.garments);
    skinBody(skin, walk.frames[0], beta, ws);
    sc.dressed = skinGarment(binding, ws);
    return sc;
  }();
  return s;
}

/// @brief The scene's garments as the paper's default cloth (material middle, dt 0.33 ms,
/// 100 steps per frame), with body collision, dressed and settled on the walk's first pose.
struct DressedWalk {
  ClothSolver solver;
  BodyCollider collider;
};

inline DressedWalk dressedWalk(const GarmentWalkScene& sc) {
  const ClothParams params = ClothParams::forMaterial("middle");  // the paper's defaults
  DressedWalk d{ClothSolver(ClothModel::fromMesh(sc.garments, params.arealDensity(),
                                                 "shirt+trousers"),
                            params),
                BodyCollider(sc.body.faces, sc.bodyFrames[0], BodyCollisionParams{},
                             bodyCollisionParts(sc.body))};
  d.solver.setGravityDirection(Vec3f(0, -1, 0));  // the body frame is y up, floor at y = 0
  TriMesh firstBody;
  firstBody.vertices = sc.bodyFrames[0];
  firstBody.faces = sc.body.faces;
  dressAndSettle(d.solver, d.collider, firstBody, sc.dressed, DressingParams{});
  return d;
}

}  // namespace simulcap::bench
