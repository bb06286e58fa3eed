#include "eval/PointToMesh.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/property_map.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <boost/iterator/counting_iterator.hpp>
#include <cmath>
#include <stdexcept>
#include <string>

#include "eval/InputChecks.h"

namespace simulcap {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using TriangleIterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleIterator>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

// k-d tree over point indices; coordinates through a property map into the point array.
using PointMap = CGAL::Pointer_property_map<Point>::const_type;
using SearchTraits =
    CGAL::Search_traits_adapter<std::size_t, PointMap, CGAL::Search_traits_3<Kernel>>;
using NeighborSearch = CGAL::Orthogonal_k_neighbor_search<SearchTraits>;
using KdTree = NeighborSearch::Tree;

Point toPoint(const Vec3f& v) { return Point(v.x(), v.y(), v.z()); }

void requireFiniteQuery(const Vec3f& q, const char* function) {
  if (!q.allFinite()) throw std::invalid_argument(std::string(function) + ": query is not finite");
}

/// out[i] = f(queries[i]) in parallel; each entry depends only on its own query.
template <class Out, class F>
std::vector<Out> parallelMap(const std::vector<Vec3f>& queries, const F& f) {
  std::vector<Out> out(queries.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, queries.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) out[i] = f(queries[i]);
                    });
  return out;
}

}  // namespace

struct PointToMesh::Impl {
  std::vector<Triangle> triangles;  // the tree holds iterators into this: never resized
  AabbTree tree;
};

PointToMesh::PointToMesh(const TriMesh& mesh) : impl_(std::make_unique<Impl>()) {
  eval_detail::requireMesh(mesh, "PointToMesh");
  impl_->triangles.reserve(mesh.faces.size());
  for (const Vec3i& f : mesh.faces) {
    impl_->triangles.emplace_back(toPoint(mesh.vertices[f[0]]), toPoint(mesh.vertices[f[1]]),
                                  toPoint(mesh.vertices[f[2]]));
  }
  impl_->tree.insert(impl_->triangles.cbegin(), impl_->triangles.cend());
  // Build both trees now, so that later const queries never trigger a lazy build.
  impl_->tree.build();
  impl_->tree.accelerate_distance_queries();
}

PointToMesh::~PointToMesh() = default;
PointToMesh::PointToMesh(PointToMesh&&) noexcept = default;
PointToMesh& PointToMesh::operator=(PointToMesh&&) noexcept = default;

ClosestPoint PointToMesh::closest(const Vec3f& q) const {
  requireFiniteQuery(q, "PointToMesh::closest");
  const Point p = toPoint(q);
  const auto [c, id] = impl_->tree.closest_point_and_primitive(p);
  ClosestPoint out;
  out.point = Vec3f(float(c.x()), float(c.y()), float(c.z()));
  out.distance = float(std::sqrt(CGAL::squared_distance(p, c)));
  out.face = int(id - impl_->triangles.cbegin());
  return out;
}

float PointToMesh::distance(const Vec3f& q) const { return closest(q).distance; }

std::vector<ClosestPoint> PointToMesh::closest(const std::vector<Vec3f>& queries) const {
  eval_detail::requireFinite(queries, "PointToMesh::closest", "query");
  return parallelMap<ClosestPoint>(queries, [this](const Vec3f& q) { return closest(q); });
}

std::vector<float> PointToMesh::distances(const std::vector<Vec3f>& queries) const {
  eval_detail::requireFinite(queries, "PointToMesh::distances", "query");
  return parallelMap<float>(queries, [this](const Vec3f& q) { return closest(q).distance; });
}

std::size_t PointToMesh::faceCount() const { return impl_->triangles.size(); }

struct PointToPointSet::Impl {
  std::vector<Point> points;  // the tree's property map points into this: never resized
  std::unique_ptr<KdTree> tree;
};

PointToPointSet::PointToPointSet(const std::vector<Vec3f>& points)
    : impl_(std::make_unique<Impl>()) {
  eval_detail::requirePoints(points, "PointToPointSet");
  impl_->points.reserve(points.size());
  for (const Vec3f& p : points) impl_->points.push_back(toPoint(p));
  const PointMap map(impl_->points.data());
  impl_->tree = std::make_unique<KdTree>(boost::counting_iterator<std::size_t>(0),
                                         boost::counting_iterator<std::size_t>(points.size()),
                                         KdTree::Splitter(), SearchTraits(map));
  impl_->tree->build();  // now, not lazily inside a concurrent query
}

PointToPointSet::~PointToPointSet() = default;
PointToPointSet::PointToPointSet(PointToPointSet&&) noexcept = default;
PointToPointSet& PointToPointSet::operator=(PointToPointSet&&) noexcept = default;

std::size_t PointToPointSet::nearest(const Vec3f& q) const {
  requireFiniteQuery(q, "PointToPointSet::nearest");
  const PointMap map(impl_->points.data());
  const NeighborSearch search(*impl_->tree, toPoint(q), 1, 0.0, true,
                              NeighborSearch::Distance(map));
  return search.begin()->first;
}

float PointToPointSet::distance(const Vec3f& q) const {
  const Point& p = impl_->points[nearest(q)];
  return float(std::sqrt(CGAL::squared_distance(toPoint(q), p)));
}

std::vector<float> PointToPointSet::distances(const std::vector<Vec3f>& queries) const {
  eval_detail::requireFinite(queries, "PointToPointSet::distances", "query");
  return parallelMap<float>(queries, [this](const Vec3f& q) { return distance(q); });
}

std::size_t PointToPointSet::size() const { return impl_->points.size(); }

}  // namespace simulcap
