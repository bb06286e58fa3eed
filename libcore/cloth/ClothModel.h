#pragma once
/// @file ClothModel.h
/// @brief One-time setup of the mass-spring cloth (paper Sec. 4.2.1, "Initialization:
/// assign mass for each vertex and calculate rest status for all the springs"): the rest
/// state is the mesh as given; every edge becomes a StretchSpring, every interior edge a
/// TorsionSpring; vertex masses come from an areal density. Everything the per-step loops
/// read is prepared here once as flat arrays (structure of arrays), including per-vertex
/// incidence lists for gathering forces without atomics.

#include <array>
#include <string>
#include <vector>

#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief All stretching springs, one per mesh edge (v0 < v1 for springs from a mesh).
struct StretchSprings {
  std::vector<int> v0, v1;
  std::vector<float> restLength;  ///< L, m
  int size() const { return static_cast<int>(v0.size()); }
};

/// @brief All torsion springs (hinges), one per interior edge, laid out as in
/// ClothForces.h: edge (v0, v1) traversed v0 -> v1 by the face of wing v2 and v1 -> v0 by
/// the face of wing v3. The stretching spring on the hinge's own edge is evaluated together
/// with the hinge (same vertices, same edge vector): edgeSpring is its index (-1 if the
/// edge has none), edgeRestLength its rest length and edgeStretch 1 (0 if none).
struct TorsionSprings {
  std::vector<int> v0, v1, v2, v3;
  std::vector<float> restAngle;  ///< signed rest dihedral angle alpha0, rad
  /// |N1|^2 and |N2|^2 at rest (N = twice the area times the normal, ClothForces.h): the
  /// torsion lever floor (ClothParams::torsionLeverFloor) is relative to these.
  std::vector<float> restNormalSq1, restNormalSq2;
  std::vector<int> edgeSpring;
  std::vector<float> edgeRestLength, edgeStretch;
  int size() const { return static_cast<int>(v0.size()); }
};

/// @brief Where every element writes its per-vertex forces so that each vertex GATHERS
/// them as one contiguous run (compressed rows): vertex i owns the force entries
/// [rowBegin[i], rowBegin[i+1]), first one per incident free spring, then one per incident
/// hinge, each in increasing element order. Free springs are the stretching springs that
/// are not on a hinge's edge (the mesh boundary): freeSprings[q] is one, and it writes its
/// force on end s (0: v0, 1: v1) to entry freeSpringEntry[2 q + s]. Hinge h writes its
/// force on vertex j (0..3 as in TorsionSprings; 0 and 1 include the edge's stretching
/// force) to hingeEntry[j H + h] (H hinges). No two elements share an entry, so the element pass
/// needs no atomics, and a vertex always sums its entries in the same order, whatever the thread
/// count.
struct ClothIncidence {
  std::vector<int> rowBegin;         ///< vertexCount() + 1
  std::vector<int> freeSprings;      ///< spring indices
  std::vector<int> freeSpringEntry;  ///< 2 per free spring
  std::vector<int> hingeEntry;       ///< 4 per torsion spring, grouped by j
  int entryCount() const { return rowBegin.empty() ? 0 : rowBegin.back(); }
};

/// @brief Empty if @p mesh can be simulated, else the first problem, naming the face,
/// vertex or edge: bad indices or non-finite positions, a face that repeats a vertex, a
/// zero-area face (smallest height < 1e-6 of its longest edge), two vertices at the same
/// position, a vertex in no face (it would have no mass), an edge shared by more than two
/// faces (non-manifold), or two faces that traverse their shared edge in the same
/// direction (inconsistent orientation: the signed dihedral angle would be meaningless).
std::string validateClothMesh(const TriMesh& mesh);

/// @brief m_i = rho * (one third of the area of every face around i): each face's mass
/// rho A_f is split equally between its three vertices (positive for every vertex of a
/// valid mesh, and the total is rho times the mesh area).
std::vector<float> vertexMassesFromArea(const TriMesh& mesh, double arealDensity);

class ClothModel {
 public:
  ClothModel() = default;

  /// @brief Builds the model of @p mesh at rest as given, masses from @p arealDensity
  /// (kg/m^2; ClothParams::arealDensity()). Throws InputError(@p source, problem) for a
  /// mesh that validateClothMesh rejects.
  static ClothModel fromMesh(const TriMesh& mesh, double arealDensity,
                             const std::string& source = "cloth mesh");

  /// @brief A model from explicit elements, for tests and extra springs (seams): rest
  /// lengths and angles are measured on @p restPositions. Indices must be in range and
  /// masses > 0 (std::invalid_argument otherwise).
  static ClothModel fromElements(std::vector<Vec3f> restPositions, std::vector<float> masses,
                                 const std::vector<std::array<int, 2>>& springs,
                                 const std::vector<std::array<int, 4>>& hinges,
                                 std::vector<Vec3i> faces = {});

  int vertexCount() const { return static_cast<int>(restPositions_.size()); }
  const std::vector<Vec3f>& restPositions() const { return restPositions_; }
  const std::vector<float>& masses() const { return masses_; }
  const std::vector<Vec3i>& faces() const { return faces_; }
  const StretchSprings& stretchSprings() const { return stretch_; }
  const TorsionSprings& torsionSprings() const { return torsion_; }
  const ClothIncidence& incidence() const { return incidence_; }
  double totalMass() const;

 private:
  void finish();  // rest lengths/angles and incidence from the element indices

  std::vector<Vec3f> restPositions_;
  std::vector<float> masses_;
  std::vector<Vec3i> faces_;  ///< kept for collisions, CCD and output
  StretchSprings stretch_;
  TorsionSprings torsion_;
  ClothIncidence incidence_;
};

}  // namespace simulcap
