#pragma once
/// @file BodyCollision.h
/// @brief Body-cloth static collision handling (paper Sec. 4.2.1, "3) Collision
/// Handling"; Provot 1997, "Collision and self-collision handling in cloth model dedicated
/// to design garments", Sec. 3-4: a vertex behind the obstacle is put back on its surface
/// and its normal velocity is removed): a ClothHooks implementation (ClothHooks.h).
///
/// The body is a closed triangle mesh whose vertices move linearly from the previous frame
/// B0 to the current one B1 across the solver's steps: at step s, B(alpha) = (1 - alpha) B0
/// + alpha B1 with alpha = solver.bodyAlpha(s). Its faces belong to parts (for the default
/// body: trunk, two arms, two legs; bodyCollisionParts): a cloth vertex keeps one contact
/// per part that can reach it, so a limb closing on the cloth from the other side (an arm
/// onto the torso, a thigh onto the other) is seen as well as the part it rests on.
///
/// Contacts (up to kMaxContacts per cloth vertex). A contact is a body triangle t and the
/// barycentric coordinates (b0, b1, b2) of the point closest to the cloth vertex x, found
/// by a walk: start at the contact's last triangle, take the closest point on it, and while
/// that point lies on an edge or a vertex move to the neighbouring face (across the edge,
/// or around the vertex) that is closer; stop at a face whose closest point is interior
/// (for a point behind that face, inside the body, only once no edge neighbour is closer)
/// or when no neighbour is closer (a local minimum of the distance on the surface; face
/// adjacency is built once). Its normal is the face normal where the point is interior,
/// else the angle-weighted pseudo-normal of the edge or vertex (Baerentzen and Aanaes 2005),
/// so that neighbouring faces do not fight over a vertex on a ridge; a face turned inside
/// out by linear blend skinning (its normal against its corners' vertex normals) uses the
/// interpolated vertex normals instead. The normal is taken at the frame's start and end
/// and interpolated in between. In each step the contact moves with the body:
///
///   p(alpha) = sum_k b_k B_tk(alpha),  n(alpha) = normalize((1 - alpha) n(0) + alpha n(1))
///   d = (x - p) . n  for every contact; the deepest one acts:  if d < thickness:
///   x += (thickness - d) n,  u = v - v_body (v_body = (p(1) - p(0)) / frame time),
///   u_n = u . n;  if u_n < 0:  v -= u_n n and the tangential part u_t shrinks by mu |u_n|
///   (Coulomb, Bridson et al. 2002 Sec. 7.2), never reversing;
///
/// then a second contact still closer than the thickness is projected likewise (a vertex
/// pinched between two parts; where they are closer than twice the thickness both cannot
/// hold and the vertex is counted in pinchedLastFrame()).
///
/// Discovery. Once per frame (beginFrame) every contact walks from its last triangle; the
/// parts without a contact are tested against the vertex: a uniform grid (cells of 2 rho,
/// rho below) holds every triangle's box swept over the frame, in the frame translating
/// with the body's mean displacement T (so a walking body's common motion does not
/// inflate the boxes); the part bits of the vertex's cell neighbourhood and one box per
/// part screen the grid query. A part
/// becomes a contact when one of its swept boxes comes within rho = thickness +
/// searchRadius of the vertex (its closest triangle among those, then walked), and stops
/// being one when its walked triangle's swept box is farther than rho. A vertex searches
/// again (walk and discovery) in a step when it moved more than searchRadius in the
/// translating frame since the last discovery: until then no triangle of a part it has no
/// contact with can come within the thickness. Its contacts walk again (no discovery) when
/// it slid more than slideRadius relative to its nearest contact point: a contact's plane
/// stands for the curved body only near its point.
///
/// search() keeps the exact closest triangle within a cutoff (grid query, for tests and
/// tools). Every vertex is handled independently (TBB over vertices, no shared writes), so
/// the result does not depend on the thread count. No allocation in a step.

#include <atomic>
#include <vector>

#include "cloth/ClothState.h"
#include "cloth/UniformGrid.h"
#include "mesh/TriMesh.h"

namespace simulcap {

class BodyModel;
class ClothSolver;
class Config;

/// @brief Constants of the body collision ("cloth.collision" in the config).
struct BodyCollisionParams {
  float thickness = 0.004f;     ///< the cloth is kept this far outside the body, m
  float searchRadius = 0.02f;   ///< discover parts again after moving this far, m
  float slideRadius = 0.005f;   ///< walk a contact again after sliding this far on it, m
  float friction = 0.3f;        ///< Coulomb coefficient mu on the relative velocity

  /// @brief Reads "cloth.collision"; out-of-range values throw UsageError naming the key.
  static BodyCollisionParams fromConfig(const Config& config);
};

/// @brief Closest point on triangle (a, b, c) to @p p (Ericson 2005, "Real-Time Collision
/// Detection" Sec. 5.1.5); writes the barycentric coordinates of the point to @p bary
/// (exactly 0 for the corners the point is not influenced by: on an edge one, at a corner
/// two).
Vec3f closestPointOnTriangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c,
                             Vec3f& bary);

/// @brief Collision parts of a body model's faces: 0 trunk (head, neck, torso, pelvis),
/// 1 left arm, 2 right arm, 3 left leg, 4 right leg, by the part label of each face's first
/// vertex. Joints within a limb (elbow, knee) are not told apart.
std::vector<int> bodyCollisionParts(const BodyModel& body);

class BodyCollider {
 public:
  /// Contacts kept per cloth vertex (one per part): enough for a vertex between two parts.
  static constexpr int kMaxContacts = 2;

  /// @brief A body with @p faces (counter-clockwise seen from outside, closed) at
  /// @p positions, which are both the previous and the current frame until
  /// setBodyPositions. @p faceParts gives each face's part (ids >= 0; parts whose ids are
  /// equal mod 32 are screened together); empty = the connected components of the faces.
  /// Throws std::invalid_argument on an out-of-range index or a wrong-sized part list.
  BodyCollider(std::vector<Vec3i> faces, const std::vector<Vec3f>& positions,
               BodyCollisionParams params = {}, std::vector<int> faceParts = {});

  /// @brief The body of the next frame: the current positions become the previous ones
  /// and @p positions (same size) the current ones. Call before solver.advanceFrame.
  void setBodyPositions(const std::vector<Vec3f>& positions);

  /// @brief The constants.
  const BodyCollisionParams& params() const { return params_; }
  /// @brief Body vertices at interpolation factor @p alpha into a caller's array.
  void bodyAt(float alpha, std::vector<Vec3f>& out) const;
  /// @brief Each face's part.
  const std::vector<int>& faceParts() const { return facePart_; }

  // --- ClothHooks -------------------------------------------------------------------
  /// @brief Builds the grid over the frame's swept triangles, walks every contact and
  /// discovers the parts within reach.
  void beginFrame(ClothSolver& s);
  /// @brief Nothing but bookkeeping (F_m is not touched).
  void beforeStep(ClothSolver&, int) { rangesDone_.store(false, std::memory_order_relaxed); }
  /// @brief Moves the contacts to bodyAlpha(step), searches again for vertices that left
  /// their neighbourhood, projects penetrating vertices out and fixes their velocity, for
  /// the vertices [begin, end) with new positions @p x and velocities @p v (called inside
  /// the solver's vertex pass, ClothHooks.h).
  void afterStepRange(ClothSolver& s, int step, int begin, int end, Vec4f* x, Vec4f* v);
  /// @brief The same for all vertices, unless the vertex pass did it already.
  void afterStep(ClothSolver& s, int step);
  /// @brief Nothing.
  void endFrame(ClothSolver&) {}

  /// @brief Vertex re-searches (walk and discovery) during the last frame's steps.
  long researchesLastFrame() const;
  /// @brief Contact walks without discovery (a vertex slid on its contact) in the last frame.
  long rewalksLastFrame() const;
  /// @brief Vertex-steps of the last frame where a vertex could not be kept the thickness
  /// away from two contacts at once (parts closer than twice the thickness).
  long pinchedLastFrame() const;
  /// @brief Vertices with at least one contact now.
  int contactCount() const;
  /// @brief Vertices with two or more contacts now.
  int multiContactCount() const;
  /// @brief Triangle of cloth vertex @p v's contact @p k (nearest first), -1 if none.
  int contactTriangle(int v, int k) const { return contactTri_[slot(v, k)]; }
  /// @brief Barycentrics of that contact's point.
  Vec3f contactBary(int v, int k) const { return contactBary_[slot(v, k)]; }
  /// @brief Unit contact normal of that contact at the frame's end.
  Vec3f contactNormal(int v, int k) const {
    const ContactPlane& c = contactPlane_[slot(v, k)];
    return toVec3(c.n0 + c.dn).normalized();
  }

  /// @brief Builds this frame's search grid (beginFrame does; for tests and tools).
  void buildGrid();
  /// @brief Closest body triangle to @p p within the frame's cutoff with the body at
  /// @p alpha (after buildGrid), its barycentrics in @p bary; -1 if none (ties: the lowest
  /// index). @p hint (a triangle or -1) is tried first: it only speeds the search up (its
  /// distance bounds the others'), never changes the result.
  int search(const Vec3f& p, float alpha, Vec3f& bary, int hint = -1) const;
  /// @brief From triangle @p start, the walk described above with the body at @p alpha:
  /// the face where it stops, the barycentrics of its closest point in @p bary and its
  /// squared distance in @p d2.
  int walk(int start, const Vec3f& p, float alpha, Vec3f& bary, float& d2) const;
  /// @brief The frame's search cutoff (valid after buildGrid).
  float cutoff() const { return cutoff_; }

 private:
  /// What a step needs of a contact: its point and normal at the frame's start (p0, n0)
  /// and their change over the frame (dp, dn): p(alpha) = p0 + alpha dp, the body's
  /// velocity there dp / frame time, n(alpha) = normalize(n0 + alpha dn). Prepared at the
  /// search; every step reads only these 64 bytes (one cache line, float4 lanes, w = 0).
  struct alignas(64) ContactPlane {
    Vec4f p0, dp, n0, dn;
  };
  /// What a step does with a vertex (mode_): no contact (only the discovery test), one
  /// contact that cannot be reached before the next walk (the tests, no plane), one or two
  /// contacts whose planes are tested, or pinned (nothing).
  enum StepMode : unsigned char { kNoContact = 0, kClear = 1, kOneContact = 2, kTwoContacts = 3, kPinned = 4 };

  std::size_t slot(int v, int k) const {
    return static_cast<std::size_t>(k) * vertices_ + static_cast<std::size_t>(v);
  }
  Vec3f bodyVertex(int j, float alpha) const {
    return (1.0f - alpha) * prev_[j] + alpha * cur_[j];
  }
  /// Walks the vertex's contacts and, with @p discover, looks for the parts without one;
  /// caches corners and normals and sets the anchors (the search of one vertex at @p alpha).
  void searchVertex(int v, const Vec3f& x, float alpha, bool discover = true);
  /// The plane of triangle @p tri's point at barycentrics @p bary.
  ContactPlane contactPlane(int tri, const Vec3f& bary) const;
  /// Unit contact normal of the closest feature of @p tri at barycentrics @p bary on body
  /// positions @p B with unit face normals @p N (see the file comment).
  Vec3f featureNormal(int tri, const Vec3f& bary, const std::vector<Vec3f>& B,
                      const std::vector<Vec3f>& N) const;
  /// Angle-weighted vertex normal (unnormalised) of body vertex @p j.
  Vec3f vertexNormal(int j, const std::vector<Vec3f>& B, const std::vector<Vec3f>& N) const;
  /// Unit face normals of positions @p B into @p N (0 for a degenerate face).
  void computeFaceNormals(const std::vector<Vec3f>& B, std::vector<Vec3f>& N) const;
  /// Squared distance from @p pm (translating frame) to triangle @p t's swept box.
  float sweptBoxDistanceSq(int t, const Vec3f& pm) const;

  std::vector<Vec3i> faces_;
  std::vector<int> facePart_;
  std::vector<int> faceNeighbour_;            ///< 3 per face: across edge (f[e], f[e+1])
  std::vector<int> vertexFaceStart_, vertexFaces_;  ///< faces around each body vertex (CSR)
  int partCount_ = 1;
  std::vector<Vec3f> prev_, cur_;
  std::vector<Vec3f> faceNormal0_, faceNormal1_;  ///< unit face normals of prev_ and cur_
  bool normals0Valid_ = false, normals1Valid_ = false;
  BodyCollisionParams params_;
  float cutoff_ = 0.0f;

  // Uniform grid (UniformGrid.h), rebuilt per frame; its cell lists are cells_ below.
  GridFrame grid_;
  float cellSize_ = 1.0f;
  std::vector<unsigned> cellParts_;         ///< per cell, the part bits of its entries
  std::vector<unsigned> cellPartsNear_;     ///< the same over its 3 x 3 x 3 neighbourhood
  std::vector<unsigned> fillMask_;          ///< scratch of the dilation
  std::vector<int> triCells_;  ///< per triangle, its cell range (6 ints, as GridFrame::cellRange)
  /// A grid entry: the triangle's box swept over the frame, copied into the cell lists so
  /// that a query reads them in sequence. A cell's entries are grouped by part (parts in
  /// increasing order, triangles in increasing order within a part), so the discovery skips
  /// the group of a part it does not look for in one jump.
  struct CellEntry {
    float lo[3], hi[3];
    int tri;
    unsigned short part;  ///< part mod 32
    unsigned short rest;  ///< entries after this one in its group (at most 65535)
    unsigned partBit() const { return 1u << part; }
  };
  /// Per triangle, contiguous: corners at the frame start and end, and its box at the end
  /// (the box at alpha lies within the interpolation of the two boxes).
  struct TriangleFrame {
    Vec3f a0, b0, c0, a1, b1, c1;
    Vec3f lo0, hi0, lo1, hi1;  ///< boxes at the start and, less T, at the end
  };
  BucketLists<CellEntry> cells_;  ///< per cell, the entries of the triangles it meets
  std::vector<TriangleFrame> triFrame_;
  std::vector<Vec3f> partLo_, partHi_;  ///< per part, the box of its swept boxes
  Vec3f translation_ = Vec3f::Zero();  ///< the body's mean displacement over the frame
  /// The grid is built in this many fixed chunks of the triangles (in parallel, merged in
  /// chunk order: the same grid for any thread count).
  static constexpr int kGridChunks = 8;
  std::vector<Vec3f> chunkPartLo_, chunkPartHi_;  ///< per chunk and part: box

  // Per cloth vertex.
  // Contacts, slot-major (slot k of vertex v at k * vertices + v), nearest first.
  int vertices_ = 0;
  std::vector<int> contactTri_;          ///< -1 = none
  std::vector<Vec3f> contactBary_;
  std::vector<ContactPlane> contactPlane_;
  // The two per-step tests of every vertex read three float4 each (the hot loop of a step):
  //   discovery again when |x - alpha T - discovered| > searchRadius,
  //   walk again when |x - slideAnchor - alpha dp| > slideRadius, where slideAnchor = p0 +
  //   offset and offset = x - p(alpha) of the nearest contact at its last walk.
  std::vector<Vec4f> discovered_;   ///< x - alpha T at the last discovery
  std::vector<Vec4f> slideAnchor_;  ///< p0 + offset of the nearest contact
  std::vector<Vec4f> slideDp_;      ///< dp of the nearest contact (0 without one)
  std::vector<unsigned char> mode_;  ///< StepMode per vertex
  std::vector<int> researched_;    ///< per vertex, re-searches in this frame
  std::vector<int> rewalked_;      ///< per vertex, contact walks without discovery
  std::vector<int> pinched_;       ///< per vertex, pinched steps in this frame
  /// Whether afterStepRange ran in this step (set from the vertex pass's threads; copied
  /// and moved with the collider).
  struct StepFlag {
    std::atomic<bool> value{false};
    StepFlag() = default;
    StepFlag(const StepFlag& o) : value(o.value.load()) {}
    StepFlag& operator=(const StepFlag& o) {
      value.store(o.value.load());
      return *this;
    }
    void store(bool b, std::memory_order m) { value.store(b, m); }
    bool load(std::memory_order m) const { return value.load(m); }
  } rangesDone_;
};

}  // namespace simulcap
