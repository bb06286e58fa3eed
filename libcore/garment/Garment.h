#pragma once
/// @file Garment.h
/// @brief Garment meshes built on the body model (issue 4, "Garments"): a region of the
/// rest (T-pose) body cut by smooth planes, offset outward by an ease, open at the hems,
/// and isotropically remeshed (CGAL) to a requested edge length. The skirt is a free tube
/// from the waist to the knees that does not follow the legs. Garments live in the body's
/// rest frame at shape beta; the simulation skins them to the first pose.

#include <Eigen/Core>
#include <vector>

#include "body/BodyModel.h"
#include "mesh/MeshQueries.h"  // signedDistanceToClosedMesh and the other queries it used to declare
#include "mesh/TriMesh.h"

namespace simulcap {

enum class GarmentType { kTShirt, kLongSleeve, kTrousers, kShorts, kSkirt };

struct GarmentOptions {
  /// Target edge length of the remeshing (metres).
  double edgeLength = 0.02;
  /// Distance from the body along its normals (metres); <= 0: garmentDefaultEase(type).
  /// For the skirt: the ease at the waist (the skirt flares below it).
  double ease = 0.0;
  /// Extra ease of the skirt at the hem over the waist (metres).
  double skirtFlare = 0.04;
  /// Iterations of the isotropic remeshing.
  int remeshIterations = 5;
};

/// @brief "tshirt", "long_sleeve", "trousers", "shorts", "skirt".
const char* garmentTypeName(GarmentType type);

/// @brief All garment types, in enum order.
const std::vector<GarmentType>& allGarmentTypes();

/// @brief The default ease of a garment type (metres): 2.5 cm for the shirts, 2 cm for the
/// trousers and shorts (a shirt's hem lies outside their waist band), 3 cm at the skirt's
/// waist.
double garmentDefaultEase(GarmentType type);

/// @brief Number of boundary loops of a garment: 4 for the shirts (neck, two sleeves,
/// waist hem), 3 for trousers and shorts (waist, two legs), 2 for the skirt.
int garmentBoundaryLoopCount(GarmentType type);

/// @brief The body's rest (T-pose) vertices at shape @p beta (empty = mean): T + S beta.
std::vector<Vec3f> restBodyVertices(const BodyModel& body, const Eigen::VectorXd& beta);

/// @brief A garment of @p type on @p body at shape @p beta (empty = mean), in the rest
/// frame: an edge-manifold with boundary, faces counter-clockwise seen from outside, vertex
/// normals set, passing validateClothMesh. std::invalid_argument for a bad beta size or a
/// non-positive edge length; std::runtime_error if the construction fails.
TriMesh makeGarment(const BodyModel& body, const Eigen::VectorXd& beta, GarmentType type,
                    const GarmentOptions& options = {});

}  // namespace simulcap
