#pragma once
/// @file GarmentDressing.h
/// @brief Starting a simulation on a posed body (issue 4, "Garments"): bind a rest-pose
/// garment to the body's skinning, skin it to the first pose, resolve what still lies inside
/// the body, and settle it for a number of frames with the body still.
///
/// Binding (once per garment and shape): every garment vertex x takes the closest point of
/// the rest body surface at shape beta, on triangle (a, b, c) with barycentrics
/// (b_a, b_b, b_c), and blends the LBS weights of the three corners,
///   w_j(x) = b_a w_j(a) + b_b w_j(b) + b_c w_j(c),
/// then smooths them over the garment's own edges (Jacobi averaging with the neighbours,
/// `smoothingIterations` times: where the garment bridges two body parts, as the crotch of
/// trousers does between the thighs, neighbouring vertices would otherwise follow different
/// bones and the first pose would stretch those edges several times over), and keeps the
/// four largest, renormalised (the body model's influence count). The
/// garment is then skinned like the body: x(pose) = sum_j w_j A_j(pose) [x_rest; 1], with
/// A_j the body's skinning transforms (SkinningWorkspace::skinTransforms).

#include <array>
#include <vector>

#include <Eigen/Core>

#include "body/BodyModel.h"
#include "body/Skinning.h"
#include "mesh/TriMesh.h"

namespace simulcap {

class ClothSolver;
class BodyCollider;

/// @brief LBS influences of garment vertices, borrowed from the body (see file comment).
struct GarmentBinding {
  std::vector<Vec3f> restVertices;  ///< the garment in the body's rest frame
  std::vector<std::array<int, kMaxInfluences>> joints;
  std::vector<std::array<float, kMaxInfluences>> weights;  ///< sum to 1 per vertex
  int vertexCount() const { return static_cast<int>(restVertices.size()); }
};

/// @brief Binds @p garment (rest frame, shape @p beta; empty beta = mean) to @p body.
/// std::invalid_argument for an empty garment or a bad beta size.
GarmentBinding bindGarmentToBody(const BodyModel& body, const Eigen::VectorXd& beta,
                                 const TriMesh& garment, int smoothingIterations = 10);

/// @brief The bound garment skinned with the transforms of the last skinBody call in
/// @p ws (same model, any pose).
std::vector<Vec3f> skinGarment(const GarmentBinding& binding, const SkinningWorkspace& ws);

class Config;

/// @brief The constants of the start of a simulation ("cloth.dressing" in the config).
struct DressingParams {
  int weightSmoothingIterations = 10;  ///< see bindGarmentToBody
  float clearance = 0.004f;  ///< vertices closer to the body than this are pushed out, m
  int settleFrames = 30;     ///< frames simulated on the still first-pose body

  /// @brief Reads "cloth.dressing"; out-of-range values throw UsageError naming the key.
  static DressingParams fromConfig(const Config& config);
};

/// @brief Moves every cloth vertex that is inside the closed @p body mesh, or closer than
/// @p clearance to it, out along the direction to its closest body point to @p clearance
/// (an exact inside test: CGAL ray parity). With @p insideOnly, vertices outside the body
/// stay where they are however close. Returns the indices of the vertices moved.
std::vector<int> resolveBodyPenetration(const TriMesh& body, float clearance,
                                        std::vector<Vec3f>& cloth, bool insideOnly = false);

/// @brief The start of a simulation: the cloth is put at @p start (the garments skinned to
/// the first pose), pushed out of @p body (resolveBodyPenetration), at rest, and simulated
/// for params.settleFrames frames with @p collider holding the still body (its current
/// positions must be @p body's). Returns the number of vertices that were pushed out.
int dressAndSettle(ClothSolver& solver, BodyCollider& collider, const TriMesh& body,
                   std::vector<Vec3f> start, const DressingParams& params);

}  // namespace simulcap
