#include "render/Rasterizer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace simulcap {

namespace {

constexpr int kSubBits = 8;  ///< fixed point: 1/256 pixel
constexpr std::int32_t kSub = 1 << kSubBits;
constexpr double kGuardPx = 524288.0;  ///< 2^19: |x * 256| < 2^27, E products < 2^57

/// ceil(a / 256) and floor(a / 256) for signed a (no reliance on arithmetic shifts).
inline std::int32_t ceilSub(std::int32_t a) {
  return a >= 0 ? (a + kSub - 1) / kSub : -((-a) / kSub);
}
inline std::int32_t floorSub(std::int32_t a) {
  return a >= 0 ? a / kSub : -((-a + kSub - 1) / kSub);
}

/// Barycentric rows of an unclipped triangle: vertex k of the face is e_k.
const Eigen::Vector3f kIdentityRows[3] = {Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY(),
                                          Eigen::Vector3f::UnitZ()};

cv::Mat copyToMat(const void* data, int w, int h, int type) {
  return cv::Mat(h, w, type, const_cast<void*>(data)).clone();
}

}  // namespace

cv::Mat RasterBuffers::depthMat() const { return copyToMat(depth.data(), width, height, CV_32FC1); }
cv::Mat RasterBuffers::faceIdMat() const {
  return copyToMat(face_id.data(), width, height, CV_32SC1);
}
cv::Mat RasterBuffers::layerIdMat() const {
  return copyToMat(layer_id.data(), width, height, CV_32SC1);
}

Rasterizer::Rasterizer(const PinholeCamera& camera, const RasterOptions& options)
    : camera_(camera), options_(options) {
  if (*camera.problem())
    throw std::invalid_argument(std::string("Rasterizer: ") + camera.problem());
  const std::size_t n = static_cast<std::size_t>(camera.width) * camera.height;
  buffers_.width = camera.width;
  buffers_.height = camera.height;
  buffers_.depth.assign(n, 0.0f);
  buffers_.face_id.assign(n, -1);
  buffers_.layer_id.assign(n, -1);
  buffers_.bary.assign(n, Eigen::Vector3f::Zero());
  dirty_x0_ = camera.width, dirty_y0_ = camera.height, dirty_x1_ = -1, dirty_y1_ = -1;
}

void Rasterizer::clear() {
  for (int y = dirty_y0_; y <= dirty_y1_; ++y) {
    const std::size_t a = buffers_.index(dirty_x0_, y), b = buffers_.index(dirty_x1_, y) + 1;
    std::fill(buffers_.depth.begin() + a, buffers_.depth.begin() + b, 0.0f);
    std::fill(buffers_.face_id.begin() + a, buffers_.face_id.begin() + b, -1);
    std::fill(buffers_.layer_id.begin() + a, buffers_.layer_id.begin() + b, -1);
    std::fill(buffers_.bary.begin() + a, buffers_.bary.begin() + b, Eigen::Vector3f::Zero());
  }
  dirty_x0_ = camera_.width, dirty_y0_ = camera_.height, dirty_x1_ = -1, dirty_y1_ = -1;
}

bool Rasterizer::projectVertex(const Vec3f& p, ScreenVertex& out) const {
  if (!(p.z() >= options_.near_m)) {  // also NaN
    out.state = 1;
    return false;
  }
  const double u = camera_.fx * p.x() / p.z() + camera_.cx;
  const double v = camera_.fy * p.y() / p.z() + camera_.cy;
  if (!(std::abs(u) < kGuardPx && std::abs(v) < kGuardPx)) {
    out.state = 2;
    return false;
  }
  out.x = static_cast<std::int32_t>(std::lround(u * kSub));
  out.y = static_cast<std::int32_t>(std::lround(v * kSub));
  out.inv_z = 1.0f / p.z();
  out.state = 0;
  return true;
}

void Rasterizer::draw(const TriMesh& mesh, int layer) { draw(mesh.vertices, mesh.faces, layer); }

void Rasterizer::draw(const TriMesh& mesh, const Eigen::Matrix4f& world_to_camera, int layer) {
  draw(mesh.vertices, mesh.faces, layer, &world_to_camera);
}

void Rasterizer::draw(const std::vector<Vec3f>& vertices, const std::vector<Vec3i>& faces,
                      int layer, const Eigen::Matrix4f* world_to_camera) {
  const std::vector<Vec3f>* cam = &vertices;
  if (world_to_camera) {
    const Eigen::Matrix3f r = world_to_camera->topLeftCorner<3, 3>();
    const Eigen::Vector3f t = world_to_camera->topRightCorner<3, 1>();
    camera_points_.resize(vertices.size());
    for (std::size_t i = 0; i < vertices.size(); ++i) camera_points_[i] = r * vertices[i] + t;
    cam = &camera_points_;
  }
  const std::size_t n = cam->size();
  screen_.resize(n);
  for (std::size_t i = 0; i < n; ++i) projectVertex((*cam)[i], screen_[i]);

  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Vec3i& idx = faces[f];
    if (static_cast<std::size_t>(idx[0]) >= n || static_cast<std::size_t>(idx[1]) >= n ||
        static_cast<std::size_t>(idx[2]) >= n) {
      throw std::invalid_argument("Rasterizer::draw: face " + std::to_string(f) +
                                  " refers to a vertex out of range");
    }
    const ScreenVertex sv[3] = {screen_[idx[0]], screen_[idx[1]], screen_[idx[2]]};
    const int states = sv[0].state | sv[1].state | sv[2].state;
    if (states == 0) {
      rasterTriangle(sv, kIdentityRows, static_cast<std::int32_t>(f), layer);
    } else if (states == 1 && !(sv[0].state && sv[1].state && sv[2].state)) {
      const Vec3f p[3] = {(*cam)[idx[0]], (*cam)[idx[1]], (*cam)[idx[2]]};
      drawClipped(p, static_cast<std::int32_t>(f), layer);
    }  // else wholly behind the near plane or beyond the guard band: dropped
  }
}

void Rasterizer::drawClipped(const Vec3f* cam, std::int32_t face, std::int32_t layer) {
  // Sutherland-Hodgman against z >= near. The crossing point of an edge is always
  // interpolated from its inside vertex to its outside one, so the two faces sharing the
  // edge compute the bit-identical point (watertight clipping).
  const float near = options_.near_m;
  Vec3f pos[4];
  Eigen::Vector3f rows[4];
  int count = 0;
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3;
    const bool in_a = cam[a].z() >= near, in_b = cam[b].z() >= near;
    if (in_a) {
      pos[count] = cam[a];
      rows[count++] = kIdentityRows[a];
    }
    if (in_a != in_b) {
      const int i = in_a ? a : b, o = in_a ? b : a;
      const float t = (near - cam[i].z()) / (cam[o].z() - cam[i].z());
      pos[count] = cam[i] + t * (cam[o] - cam[i]);
      pos[count].z() = near;
      rows[count++] = (1.0f - t) * kIdentityRows[i] + t * kIdentityRows[o];
    }
  }
  ScreenVertex sv[4];
  for (int k = 0; k < count; ++k) {
    if (!projectVertex(pos[k], sv[k])) return;  // beyond the guard band
  }
  rasterTriangle(sv, rows, face, layer);
  if (count == 4) {
    const ScreenVertex sv2[3] = {sv[0], sv[2], sv[3]};
    const Eigen::Vector3f rows2[3] = {rows[0], rows[2], rows[3]};
    rasterTriangle(sv2, rows2, face, layer);
  }
}

void Rasterizer::rasterTriangle(const ScreenVertex* in, const Eigen::Vector3f* in_rows,
                                std::int32_t face, std::int32_t layer) {
  // Orientation: with y pointing down, a triangle facing the camera has a negative
  // screen-space area; reorder so that area2 > 0 and E_i > 0 inside.
  int order[3] = {0, 1, 2};
  std::int64_t area2 = std::int64_t(in[1].x - in[0].x) * (in[2].y - in[0].y) -
                       std::int64_t(in[1].y - in[0].y) * (in[2].x - in[0].x);
  if (area2 == 0) return;  // degenerate or seen edge-on
  if (area2 < 0) {
    std::swap(order[1], order[2]);
    area2 = -area2;
  } else if (options_.cull_back_faces) {
    return;
  }
  const ScreenVertex v[3] = {in[order[0]], in[order[1]], in[order[2]]};
  const Eigen::Vector3f rows[3] = {in_rows[order[0]], in_rows[order[1]], in_rows[order[2]]};

  // Pixel centres inside the bounding box, clamped to the image.
  const int w = buffers_.width, h = buffers_.height;
  const int px0 = std::max(0, ceilSub(std::min({v[0].x, v[1].x, v[2].x})));
  const int px1 = std::min(w - 1, floorSub(std::max({v[0].x, v[1].x, v[2].x})));
  const int py0 = std::max(0, ceilSub(std::min({v[0].y, v[1].y, v[2].y})));
  const int py1 = std::min(h - 1, floorSub(std::max({v[0].y, v[1].y, v[2].y})));
  if (px0 > px1 || py0 > py1) return;

  // Edge i runs a -> b opposite vertex i: E_i(p) = (b - a) x (p - a) = dx (py - ay) - dy (px - ax).
  // Top-left rule (y down, interior on the E > 0 side): top edge dy == 0 && dx > 0, left
  // edge dy < 0. Other edges get bias 1 so that "E - bias >= 0" means "E > 0" there.
  std::int64_t e_start[3], step_x[3], step_y[3], bias[3];
  const std::int64_t sx = std::int64_t(px0) * kSub, sy = std::int64_t(py0) * kSub;
  for (int i = 0; i < 3; ++i) {
    const ScreenVertex& a = v[(i + 1) % 3];
    const ScreenVertex& b = v[(i + 2) % 3];
    const std::int64_t dx = b.x - a.x, dy = b.y - a.y;
    const bool top_left = (dy == 0 && dx > 0) || dy < 0;
    bias[i] = top_left ? 0 : 1;
    e_start[i] = dx * (sy - a.y) - dy * (sx - a.x) - bias[i];
    step_x[i] = -dy * kSub;
    step_y[i] = dx * kSub;
  }
  // 1/z = sum_i E_i k_i with k_i = (1/z_i) / area2, and the original face's barycentrics
  // are b = z sum_i E_i k_i rows_i (rows_i: barycentrics of sub-triangle vertex i).
  const float inv_area = 1.0f / static_cast<float>(area2);
  const float k[3] = {v[0].inv_z * inv_area, v[1].inv_z * inv_area, v[2].inv_z * inv_area};

  // Hand-written for speed. Pixels are visited in spans along the LONGER side of the
  // bounding box (rows, or columns for a tall triangle), so that the per-span set-up is
  // paid as rarely as possible. Each span's covered part [lo, hi] is solved from the edge
  // functions (see below), so the inner loop runs over covered pixels only and needs no
  // coverage branch.
  const bool columns = (py1 - py0) > (px1 - px0);
  const int len = columns ? py1 - py0 : px1 - px0;  // span length - 1
  const int outer_count = columns ? px1 - px0 : py1 - py0;
  const std::ptrdiff_t inner_stride = columns ? w : 1, outer_stride = columns ? 1 : w;
  const std::int64_t* step_in = columns ? step_y : step_x;
  const std::int64_t* step_out = columns ? step_x : step_y;

  // Span solve without data-dependent branches (they would mispredict at every span):
  // the crossing of edge i along the span is estimated in float, x = -E_i(0) / step_i, and
  // clamped to the span (relative error ~2e-7, so < 1e-3 px over any span). Any estimate
  // within 1 px of the true crossing puts the exact integer answer among three candidates
  // around floor(x), which two exact integer tests of E pick from.
  float inv_step[3];
  for (int i = 0; i < 3; ++i) inv_step[i] = step_in[i] != 0 ? 1.0f / float(step_in[i]) : 0.0f;
  // Along a span the interpolants are affine in the pixel offset t from the span's first
  // covered pixel: l_i(t) = (E_i(lo) + t step_i) k_i, 1/z = sum_i l_i(t), and the original
  // face's unnormalised barycentrics q(t) = sum_i l_i(t) rows_i (b = q z). They are
  // evaluated in float from the exact integer E at lo (no accumulation along the mesh).
  const Eigen::Vector3f l_in(step_in[0] * k[0], step_in[1] * k[1], step_in[2] * k[2]);
  const float w_in = l_in.sum();
  const Eigen::Vector3f q_in = l_in[0] * rows[0] + l_in[1] * rows[1] + l_in[2] * rows[2];
  const float len_f = static_cast<float>(len);

  float* depth = buffers_.depth.data();
  std::int32_t* face_id = buffers_.face_id.data();
  std::int32_t* layer_id = buffers_.layer_id.data();
  Eigen::Vector3f* bary = buffers_.bary.data();
  std::int64_t e[3] = {e_start[0], e_start[1], e_start[2]};
  std::ptrdiff_t span_start = static_cast<std::ptrdiff_t>(buffers_.index(px0, py0));
  for (int o = 0; o <= outer_count; ++o, span_start += outer_stride) {
    if (o > 0) {
      for (int i = 0; i < 3; ++i) e[i] += step_out[i];
    }
    // Pixels n = 0..len of the span where every E_i(n) = e[i] + n step_in[i] >= 0.
    std::int64_t lo = 0, hi = len;
    for (int i = 0; i < 3; ++i) {
      const std::int64_t s = step_in[i];
      // Crossing estimate clamped to [0, len + 1]; floor(x) is within one of the answer.
      const float x = std::min(std::max(-float(e[i]) * inv_step[i], 0.0f), len_f + 1.0f);
      const std::int64_t t = static_cast<std::int64_t>(x);
      const std::int64_t et = e[i] + t * s, et1 = et + s;
      // s > 0: first n with E(n) >= 0 is floor(x) + {0, 1, 2}.
      const std::int64_t first = t + (et < 0) + (et1 < 0);
      // s < 0: last n with E(n) >= 0 is floor(x) + {-1, 0, 1}.
      const std::int64_t last = t - 1 + (et >= 0) + (et1 >= 0);
      // s == 0: all of the span or none of it.
      lo = std::max(lo, s > 0 ? first : 0);
      hi = std::min(hi, s < 0 ? last : (s == 0 && e[i] < 0) ? -1 : hi);
    }
    if (lo > hi) continue;

    float l[3];
    for (int i = 0; i < 3; ++i) l[i] = static_cast<float>(e[i] + lo * step_in[i] + bias[i]) * k[i];
    const float w_lo = l[0] + l[1] + l[2];
    const Eigen::Vector3f q_lo = l[0] * rows[0] + l[1] * rows[1] + l[2] * rows[2];
    std::ptrdiff_t p = span_start + lo * inner_stride;
    for (std::int64_t i = lo; i <= hi; ++i, p += inner_stride) {
      const float t = static_cast<float>(i - lo);
      const float inv_z = w_lo + t * w_in;
      const float d = depth[p];
      if (d > 0 && inv_z * d <= 1.0f) continue;  // not nearer than what is there
      const float z = 1.0f / inv_z;
      depth[p] = z;
      face_id[p] = face;
      layer_id[p] = layer;
      bary[p] = (q_lo + t * q_in) * z;
    }
  }
  dirty_x0_ = std::min(dirty_x0_, px0), dirty_x1_ = std::max(dirty_x1_, px1);
  dirty_y0_ = std::min(dirty_y0_, py0), dirty_y1_ = std::max(dirty_y1_, py1);
}

const RasterBuffers& Rasterizer::render(const TriMesh& mesh) {
  clear();
  draw(mesh, 0);
  return buffers_;
}

const RasterBuffers& Rasterizer::render(const std::vector<const TriMesh*>& meshes) {
  clear();
  for (std::size_t i = 0; i < meshes.size(); ++i) draw(*meshes[i], static_cast<int>(i));
  return buffers_;
}

const RasterBuffers& Rasterizer::render(const std::vector<const TriMesh*>& meshes,
                                        const Eigen::Matrix4f& world_to_camera) {
  clear();
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    draw(*meshes[i], world_to_camera, static_cast<int>(i));
  }
  return buffers_;
}

}  // namespace simulcap
