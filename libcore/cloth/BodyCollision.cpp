#include "cloth/BodyCollision.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <tuple>

#include "base/Error.h"
#include "body/BodyModel.h"
#include "cloth/ClothSolver.h"
#include "config/Config.h"

namespace simulcap {

namespace {

/// How far a contact walk may go in one search (faces); a walk that has not settled by
/// then stops where it is (it only ever moves closer).
constexpr int kMaxWalkSteps = 128;

/// Number of barycentric coordinates that are exactly 0 (0: interior, 1: edge, 2: corner).
int zeroCount(const Vec3f& b) { return (b[0] == 0.0f) + (b[1] == 0.0f) + (b[2] == 0.0f); }

Vec3f unitNormal(const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  const Vec3f n = (b - a).cross(c - a);
  const float l = n.norm();
  return l > 0.0f ? Vec3f(n / l) : Vec3f::Zero();
}

/// Union-find root with path halving.
int findRoot(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

BodyCollisionParams BodyCollisionParams::fromConfig(const Config& config) {
  BodyCollisionParams p;
  p.thickness = config.get<float>("cloth.collision.thickness_m");
  p.searchRadius = config.get<float>("cloth.collision.search_radius_m");
  p.slideRadius = config.get<float>("cloth.collision.slide_radius_m");
  p.friction = config.get<float>("cloth.collision.friction");
  auto check = [](const char* key, float v, bool positive) {
    if (!std::isfinite(v) || v < 0.0f || (positive && v == 0.0f)) {
      throw UsageError(std::string("config: ") + key + " must be " + (positive ? "> 0" : ">= 0") +
                       ", got " + std::to_string(v));
    }
  };
  check("cloth.collision.thickness_m", p.thickness, false);
  check("cloth.collision.search_radius_m", p.searchRadius, true);
  check("cloth.collision.slide_radius_m", p.slideRadius, true);
  check("cloth.collision.friction", p.friction, false);
  return p;
}

std::vector<int> bodyCollisionParts(const BodyModel& body) {
  std::vector<int> parts(body.faces.size(), 0);
  for (std::size_t f = 0; f < body.faces.size(); ++f) {
    switch (body.partLabels[body.faces[f][0]]) {
      case BodyPart::kLeftUpperArm: case BodyPart::kLeftForearm: case BodyPart::kLeftHand:
        parts[f] = 1; break;
      case BodyPart::kRightUpperArm: case BodyPart::kRightForearm: case BodyPart::kRightHand:
        parts[f] = 2; break;
      case BodyPart::kLeftThigh: case BodyPart::kLeftShin: case BodyPart::kLeftFoot:
        parts[f] = 3; break;
      case BodyPart::kRightThigh: case BodyPart::kRightShin: case BodyPart::kRightFoot:
        parts[f] = 4; break;
      default:
        parts[f] = 0;  // head, neck, torso, pelvis
    }
  }
  return parts;
}

BodyCollider::BodyCollider(std::vector<Vec3i> faces, const std::vector<Vec3f>& positions,
                           BodyCollisionParams params, std::vector<int> faceParts)
    : faces_(std::move(faces)), facePart_(std::move(faceParts)), prev_(positions),
      cur_(positions), params_(params) {
  const int n = static_cast<int>(positions.size());
  const int nf = static_cast<int>(faces_.size());
  for (const Vec3i& f : faces_) {
    for (int k = 0; k < 3; ++k) {
      if (f[k] < 0 || f[k] >= n) throw std::invalid_argument("BodyCollider: bad face index");
    }
  }
  if (faces_.empty()) throw std::invalid_argument("BodyCollider: no faces");
  // Faces around each vertex (CSR) and the neighbour across each edge.
  vertexFaceStart_.assign(n + 1, 0);
  for (const Vec3i& f : faces_)
    for (int k = 0; k < 3; ++k) ++vertexFaceStart_[f[k] + 1];
  for (int j = 0; j < n; ++j) vertexFaceStart_[j + 1] += vertexFaceStart_[j];
  vertexFaces_.resize(vertexFaceStart_[n]);
  std::vector<int> cursor(vertexFaceStart_.begin(), vertexFaceStart_.end() - 1);
  for (int t = 0; t < nf; ++t)
    for (int k = 0; k < 3; ++k) vertexFaces_[cursor[faces_[t][k]]++] = t;
  faceNeighbour_.assign(3 * nf, -1);
  for (int t = 0; t < nf; ++t) {
    for (int e = 0; e < 3; ++e) {
      const int a = faces_[t][e], b = faces_[t][(e + 1) % 3];
      // The face that traverses the edge the other way (b -> a); any one if non-manifold.
      for (int i = vertexFaceStart_[a]; i < vertexFaceStart_[a + 1]; ++i) {
        const int u = vertexFaces_[i];
        if (u == t) continue;
        const Vec3i& g = faces_[u];
        for (int k = 0; k < 3; ++k) {
          if (g[k] == b && g[(k + 1) % 3] == a) faceNeighbour_[3 * t + e] = u;
        }
      }
    }
  }
  if (facePart_.empty()) {
    // Parts = connected components (faces sharing a vertex).
    std::vector<int> parent(n);
    std::iota(parent.begin(), parent.end(), 0);
    for (const Vec3i& f : faces_) {
      parent[findRoot(parent, f[1])] = findRoot(parent, f[0]);
      parent[findRoot(parent, f[2])] = findRoot(parent, f[0]);
    }
    std::vector<int> id(n, -1);
    int next = 0;
    facePart_.resize(nf);
    for (int t = 0; t < nf; ++t) {
      const int r = findRoot(parent, faces_[t][0]);
      if (id[r] < 0) id[r] = next++;
      facePart_[t] = id[r];
    }
  }
  if (static_cast<int>(facePart_.size()) != nf) {
    throw std::invalid_argument("BodyCollider: " + std::to_string(facePart_.size()) +
                                " face parts for " + std::to_string(nf) + " faces");
  }
  partCount_ = 1;
  for (int p : facePart_) {
    if (p < 0) throw std::invalid_argument("BodyCollider: negative face part");
    partCount_ = std::max(partCount_, p + 1);
  }
}

void BodyCollider::setBodyPositions(const std::vector<Vec3f>& positions) {
  if (positions.size() != cur_.size()) {
    throw std::invalid_argument("BodyCollider::setBodyPositions: size mismatch");
  }
  prev_.swap(cur_);
  cur_ = positions;  // same size: reuses the capacity
  faceNormal0_.swap(faceNormal1_);  // the previous end's normals are this start's
  normals0Valid_ = normals1Valid_;
  normals1Valid_ = false;
}

void BodyCollider::bodyAt(float alpha, std::vector<Vec3f>& out) const {
  out.resize(cur_.size());
  for (std::size_t j = 0; j < cur_.size(); ++j) out[j] = bodyVertex(static_cast<int>(j), alpha);
}

int BodyCollider::contactCount() const {
  int c = 0;
  for (int v = 0; v < vertices_; ++v) c += contactTri_[slot(v, 0)] >= 0;
  return c;
}

int BodyCollider::multiContactCount() const {
  int c = 0;
  for (int v = 0; v < vertices_; ++v) c += contactTri_[slot(v, 1)] >= 0;
  return c;
}

void BodyCollider::computeFaceNormals(const std::vector<Vec3f>& B, std::vector<Vec3f>& N) const {
  N.resize(faces_.size());
  const int nf = static_cast<int>(faces_.size());
  tbb::parallel_for(tbb::blocked_range<int>(0, nf, 2048), [&](const tbb::blocked_range<int>& r) {
    for (int t = r.begin(); t < r.end(); ++t) {
      const Vec3i& f = faces_[t];
      N[t] = unitNormal(B[f[0]], B[f[1]], B[f[2]]);
    }
  });
}

int BodyCollider::walk(int start, const Vec3f& p, float alpha, Vec3f& bary, float& d2) const {
  const float beta = 1.0f - alpha;
  auto closest = [&](int t, Vec3f& b) {
    const TriangleFrame& tf = triFrame_[t];
    const Vec3f q = closestPointOnTriangle(p, beta * tf.a0 + alpha * tf.a1,
                                           beta * tf.b0 + alpha * tf.b1,
                                           beta * tf.c0 + alpha * tf.c1, b);
    return (q - p).squaredNorm();
  };
  int t = start;
  d2 = closest(t, bary);
  for (int step = 0; step < kMaxWalkSteps; ++step) {
    const int zeros = zeroCount(bary);
    // An interior closest point is a local minimum for a point in front of the face; one
    // behind it (inside the body) may still be closer to a neighbour.
    bool behind = false;
    if (zeros == 0) {
      const TriangleFrame& tf = triFrame_[t];
      const Vec3f a = beta * tf.a0 + alpha * tf.a1, b = beta * tf.b0 + alpha * tf.b1,
                  c = beta * tf.c0 + alpha * tf.c1;
      behind = (p - a).dot((b - a).cross(c - a)) < 0.0f;
      if (!behind) break;
    }
    int bestT = t;
    float bestD2 = d2;
    Vec3f bestB = bary, b;
    auto tryFace = [&](int u) {
      if (u < 0 || u == t) return;
      const float e2 = closest(u, b);
      if (e2 < bestD2 || (e2 == bestD2 && bestT != t && u < bestT)) bestD2 = e2, bestT = u, bestB = b;
    };
    if (behind) {
      for (int e = 0; e < 3; ++e) tryFace(faceNeighbour_[3 * t + e]);
    } else if (zeros == 1) {
      const int k = bary[0] == 0.0f ? 0 : bary[1] == 0.0f ? 1 : 2;  // the edge opposite corner k
      tryFace(faceNeighbour_[3 * t + (k + 1) % 3]);
    } else {
      const int k = bary[0] != 0.0f ? 0 : bary[1] != 0.0f ? 1 : 2;  // at corner k
      const int j = faces_[t][k];
      for (int i = vertexFaceStart_[j]; i < vertexFaceStart_[j + 1]; ++i) tryFace(vertexFaces_[i]);
    }
    if (bestT == t || !(bestD2 < d2)) break;  // no neighbour strictly closer
    t = bestT, d2 = bestD2, bary = bestB;
  }
  return t;
}

Vec3f BodyCollider::vertexNormal(int j, const std::vector<Vec3f>& B,
                                 const std::vector<Vec3f>& N) const {
  Vec3f n = Vec3f::Zero();
  for (int i = vertexFaceStart_[j]; i < vertexFaceStart_[j + 1]; ++i) {
    const Vec3i& f = faces_[vertexFaces_[i]];
    const int k = f[0] == j ? 0 : f[1] == j ? 1 : 2;
    const Vec3f e1 = B[f[(k + 1) % 3]] - B[j], e2 = B[f[(k + 2) % 3]] - B[j];
    const float l1 = e1.norm(), l2 = e2.norm();
    if (!(l1 > 0.0f && l2 > 0.0f)) continue;
    const float angle = std::acos(std::clamp(e1.dot(e2) / (l1 * l2), -1.0f, 1.0f));
    n += angle * N[vertexFaces_[i]];
  }
  return n;
}

Vec3f BodyCollider::featureNormal(int t, const Vec3f& bary, const std::vector<Vec3f>& B,
                                  const std::vector<Vec3f>& N) const {
  const Vec3i& f = faces_[t];
  const Vec3f& nf = N[t];
  const int zeros = zeroCount(bary);
  Vec3f n;
  if (zeros == 0) {
    // A face turned inside out by the skinning (a crushed fold) points against its
    // neighbours: then the neighbours' normals stand in for it.
    Vec3f around = Vec3f::Zero();
    for (int e = 0; e < 3; ++e) {
      const int u = faceNeighbour_[3 * t + e];
      if (u >= 0) around += N[u];
    }
    n = nf.dot(around) < 0.0f ? around : nf;
  } else if (zeros == 1) {
    // The edge's pseudo-normal: the sum of its two faces' normals.
    const int k = bary[0] == 0.0f ? 0 : bary[1] == 0.0f ? 1 : 2;
    const int u = faceNeighbour_[3 * t + (k + 1) % 3];
    n = u >= 0 ? Vec3f(nf + N[u]) : nf;
  } else {
    const int k = bary[0] != 0.0f ? 0 : bary[1] != 0.0f ? 1 : 2;
    n = vertexNormal(f[k], B, N);
  }
  const float l = n.norm();
  return l > 0.0f ? Vec3f(n / l) : nf;
}

BodyCollider::ContactPlane BodyCollider::contactPlane(int t, const Vec3f& b) const {
  const TriangleFrame& tf = triFrame_[t];
  const Vec3f p0 = b[0] * tf.a0 + b[1] * tf.b0 + b[2] * tf.c0;
  const Vec3f n0 = featureNormal(t, b, prev_, faceNormal0_);
  ContactPlane c;
  c.p0 = toVec4(p0);
  c.dp = toVec4(b[0] * tf.a1 + b[1] * tf.b1 + b[2] * tf.c1 - p0);
  c.n0 = toVec4(n0);
  c.dn = toVec4(featureNormal(t, b, cur_, faceNormal1_) - n0);
  return c;
}

void BodyCollider::searchVertex(int v, const Vec3f& x, float alpha, bool discover) {
  const float rho = params_.thickness + params_.searchRadius, rho2 = rho * rho;
  const Vec3f pm = x - alpha * translation_;  // x in the translating frame of the grid

  // Candidates: the walked contacts, then one per part discovered (at most 32 + K).
  struct Candidate {
    int tri;
    Vec3f bary;
    float d2;
  };
  Candidate cand[kMaxContacts + 32];
  int nc = 0;
  unsigned have = 0;
  for (int k = 0; k < kMaxContacts; ++k) {
    const int last = contactTri_[slot(v, k)];
    if (last < 0) continue;
    Vec3f b;
    float d2;
    const int t = walk(last, x, alpha, b, d2);
    if (sweptBoxDistanceSq(t, pm) > rho2) continue;  // that part moved out of reach
    bool dup = false;
    for (int i = 0; i < nc; ++i) dup = dup || cand[i].tri == t;
    if (dup) continue;
    cand[nc++] = {t, b, d2};
    have |= 1u << (facePart_[t] & 31);
  }
  // Discovery: parts without a contact whose swept boxes come within rho.
  unsigned want = 0;
  if (discover) discovered_[v] = toVec4(pm);
  for (int p = 0; discover && p < partCount_; ++p) {
    if (have & (1u << (p & 31))) continue;
    const float g2 = ((partLo_[p] - pm).cwiseMax(0.0f) + (pm - partHi_[p]).cwiseMax(0.0f)).squaredNorm();
    if (g2 <= rho2) want |= 1u << (p & 31);
  }
  if (want) {
    // A seed per wanted part: its first triangle (cells and entries in their fixed order)
    // whose swept box is within rho; the walk then finds that part's closest point.
    int seed[32];
    for (int i = 0; i < 32; ++i) seed[i] = -1;
    int c[6];
    const bool inside = grid_.cellRange(pm, pm, rho, c);
    // The part bits near the vertex's cell first: most vertices have no other part in reach.
    const int home = grid_.index(grid_.clampedCell(pm[0], 0), grid_.clampedCell(pm[1], 1),
                                 grid_.clampedCell(pm[2], 2));
    want &= inside ? cellPartsNear_[home] : 0u;
    for (int z = c[2]; want && inside && z <= c[5]; ++z)
      for (int y = c[1]; want && y <= c[4]; ++y)
        for (int xx = c[0]; want && xx <= c[3]; ++xx) {
          const int cell = grid_.index(xx, y, z);
          if (!(cellParts_[cell] & want)) continue;
          for (int i = cells_.start[cell]; want && i < cells_.start[cell + 1]; ++i) {
            const CellEntry& e = cells_.items[i];
            if (!(e.partBit() & want)) {
              i += e.rest;  // past this part's group
              continue;
            }
            float g2 = 0.0f;
            for (int a = 0; a < 3; ++a) {
              const float g = std::max({e.lo[a] - pm[a], pm[a] - e.hi[a], 0.0f});
              g2 += g * g;
            }
            if (g2 > rho2) continue;
            seed[e.part] = e.tri;
            want &= ~e.partBit();
          }
        }
    for (int bit = 0; bit < 32; ++bit) {
      if (seed[bit] < 0) continue;
      Vec3f b;
      float d2;
      const int t = walk(seed[bit], x, alpha, b, d2);
      bool dup = false;
      for (int i = 0; i < nc; ++i) dup = dup || cand[i].tri == t;
      if (!dup) cand[nc++] = {t, b, d2};
    }
  }
  // The nearest kMaxContacts, nearest first (ties: lower triangle index).
  std::sort(cand, cand + nc, [](const Candidate& a, const Candidate& b) {
    return std::tie(a.d2, a.tri) < std::tie(b.d2, b.tri);
  });
  for (int k = 0; k < kMaxContacts; ++k) {
    const std::size_t i = slot(v, k);
    if (k < nc) {
      contactTri_[i] = cand[k].tri;
      contactBary_[i] = cand[k].bary;
      contactPlane_[i] = contactPlane(cand[k].tri, cand[k].bary);
    } else {
      contactTri_[i] = -1;
    }
  }
  if (nc == 0) {
    mode_[v] = kNoContact;
    slideAnchor_[v] = slideDp_[v] = Vec4f::Zero();  // never tested without a contact
    return;
  }
  const ContactPlane& c0 = contactPlane_[slot(v, 0)];
  const Vec3f dp = toVec3(c0.dp), dn = toVec3(c0.dn);
  const Vec3f offset = x - (toVec3(c0.p0) + alpha * dp);
  slideAnchor_[v] = c0.p0 + toVec4(offset);
  slideDp_[v] = c0.dp;
  mode_[v] = nc >= 2 ? kTwoContacts : kOneContact;
  if (nc == 1) {
    // Until its next walk the vertex stays within slideRadius of offset from the contact
    // point, and the normal turns by at most the arc from n0 to n1, whose length is below
    // (pi / 2) |n1 - n0|: d = (x - p) . n >= offset . n(now) - slideRadius, and offset .
    // n(now) >= offset . n(search) - |offset| 1.6 |dn|. Far enough, no step needs the plane.
    const Vec3f n = (toVec3(c0.n0) + alpha * dn).normalized();
    const float margin =
        offset.dot(n) - params_.slideRadius - 1.6f * offset.norm() * dn.norm() - 1e-5f;
    if (margin > params_.thickness) mode_[v] = kClear;
  }
}

void BodyCollider::beginFrame(ClothSolver& s) {
  const int n = s.vertexCount();
  if (n != vertices_) {  // last frame's contacts stay as the walks' starts
    vertices_ = n;
    contactTri_.assign(static_cast<std::size_t>(n) * kMaxContacts, -1);
    contactBary_.resize(contactTri_.size());
    contactPlane_.resize(contactTri_.size());
  }
  if (!normals0Valid_) computeFaceNormals(prev_, faceNormal0_);
  if (!normals1Valid_) computeFaceNormals(cur_, faceNormal1_);
  normals0Valid_ = normals1Valid_ = true;
  discovered_.resize(n);
  slideAnchor_.resize(n);
  slideDp_.resize(n);
  mode_.resize(n);
  researched_.assign(n, 0);
  rewalked_.assign(n, 0);
  pinched_.assign(n, 0);
  buildGrid();
  const std::vector<Vec4f>& x = s.state().x;
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 256), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      searchVertex(v, toVec3(x[v]), 0.0f);
      if (s.isPinned(v)) mode_[v] = kPinned;  // its contacts stay as next frame's starts
    }
  });
}

void BodyCollider::afterStepRange(ClothSolver& s, int step, int begin, int end, Vec4f* X,
                                  Vec4f* V) {
  rangesDone_.store(true, std::memory_order_relaxed);
  const float alpha = s.bodyAlpha(step);
  const float invFrame =
      1.0f / (static_cast<float>(s.params().stepsPerFrame) * s.params().dt);
  const float thick = params_.thickness, r2 = params_.searchRadius * params_.searchRadius;
  const float s2 = params_.slideRadius * params_.slideRadius;
  const float mu = params_.friction;
  const Vec4f shift = toVec4(alpha * translation_);
  const int n = s.vertexCount();
  unsigned char* mode = mode_.data();
  const Vec4f* discovered = discovered_.data();
  const Vec4f* slideAnchor = slideAnchor_.data();
  const Vec4f* slideDp = slideDp_.data();
  const ContactPlane* plane0 = contactPlane_.data();
  const ContactPlane* plane1 = contactPlane_.data() + n;
  for (int v = begin; v < end; ++v) {
    unsigned m = mode[v];
    if (m == kPinned) continue;
    Vec4f x = X[v];
    // The two tests, on float4 lanes (w = 0).
    if ((x - shift - discovered[v]).squaredNorm() > r2) {
      searchVertex(v, toVec3(x), alpha);
      ++researched_[v];
      m = mode[v];
    } else if (m != kNoContact && (x - slideAnchor[v] - alpha * slideDp[v]).squaredNorm() > s2) {
      searchVertex(v, toVec3(x), alpha, /*discover=*/false);
      ++rewalked_[v];
      m = mode[v];
    }
    if (m < kOneContact) continue;
    // Every contact's plane at alpha; the deepest acts first.
    const ContactPlane* c[kMaxContacts] = {&plane0[v], &plane1[v]};
    const int count = m == kTwoContacts ? 2 : 1;
    Vec4f p[kMaxContacts], nrm[kMaxContacts];
    float d[kMaxContacts];
    bool clearOfAll = true;
    for (int k = 0; k < count; ++k) {
      p[k] = c[k]->p0 + alpha * c[k]->dp;
      nrm[k] = c[k]->n0 + alpha * c[k]->dn;
      // Most tested vertices are farther than the thickness: (x - p) . n~ >= thickness
      // |n~| with the unnormalised n~ needs no square root (a zero n~ never acts).
      const float len2 = nrm[k].squaredNorm();
      const float side = (x - p[k]).dot(nrm[k]);
      clearOfAll = clearOfAll && !(len2 > 0.0f && !(side > 0.0f && side * side >= thick * thick * len2));
    }
    if (clearOfAll) continue;
    for (int k = 0; k < count; ++k) {
      const float len2 = nrm[k].squaredNorm();
      nrm[k] *= len2 > 0.0f ? 1.0f / std::sqrt(len2) : 0.0f;
      d[k] = len2 > 0.0f ? (x - p[k]).dot(nrm[k]) : thick;
    }
    int order[kMaxContacts] = {0, 1};
    if (count == 2 && d[1] < d[0]) std::swap(order[0], order[1]);
    if (d[order[0]] >= thick) continue;
    Vec4f vel = V[v];
    for (int i = 0; i < count; ++i) {
      const int k = order[i];
      const float dk = (x - p[k]).dot(nrm[k]);
      if (dk >= thick) continue;
      x += (thick - dk) * nrm[k];
      const Vec4f vBody = c[k]->dp * invFrame;
      const Vec4f u = vel - vBody;
      const float un = u.dot(nrm[k]);
      if (un >= 0.0f) continue;
      Vec4f ut = u - un * nrm[k];
      const float utLen = ut.norm();
      if (utLen > 0.0f) ut *= std::max(0.0f, 1.0f - mu * (-un) / utLen);
      vel = vBody + ut;
    }
    // Squeezed between two parts closer than twice the thickness: the later projection
    // undid the first.
    if (count == 2 && (x - p[order[0]]).dot(nrm[order[0]]) < thick - 1e-4f) ++pinched_[v];
    X[v] = x;
    V[v] = vel;
  }
}

void BodyCollider::afterStep(ClothSolver& s, int step) {
  if (rangesDone_.load(std::memory_order_relaxed)) return;  // done in the vertex pass
  Vec4f* x = s.state().x.data();
  Vec4f* v = s.state().v.data();
  tbb::parallel_for(tbb::blocked_range<int>(0, s.vertexCount(), 256),
                    [&](const tbb::blocked_range<int>& r) {
                      afterStepRange(s, step, r.begin(), r.end(), x, v);
                    },
                    tbb::static_partitioner());
  rangesDone_.store(false, std::memory_order_relaxed);
}

long BodyCollider::researchesLastFrame() const {
  long sum = 0;
  for (int r : researched_) sum += r;
  return sum;
}

long BodyCollider::rewalksLastFrame() const {
  long sum = 0;
  for (int r : rewalked_) sum += r;
  return sum;
}

long BodyCollider::pinchedLastFrame() const {
  long sum = 0;
  for (int r : pinched_) sum += r;
  return sum;
}

}  // namespace simulcap
