#include "mesh/MeshSection.h"

#include <map>
#include <utility>

namespace simulcap {

std::vector<std::vector<Vec3f>> planeSectionLoops(const TriMesh& m, int axis, float value, std::vector<bool>* closed) {
  using Edge = std::pair<int, int>;
  auto above = [&](int v) { return m.vertices[v][axis] >= value; };
  // Each cut face links the two edges it crosses; each crossed edge lies on two faces (one
  // on an open surface's border).
  std::map<Edge, std::vector<Edge>> links;
  for (const Vec3i& f : m.faces) {
    std::vector<Edge> crossed;
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3];
      if (above(a) != above(b)) crossed.push_back(std::minmax(a, b));
    }
    if (crossed.size() == 2) links[crossed[0]].push_back(crossed[1]), links[crossed[1]].push_back(crossed[0]);
  }
  auto point = [&](const Edge& e) {
    const Vec3f &p = m.vertices[e.first], &q = m.vertices[e.second];
    const float t = (value - p[axis]) / (q[axis] - p[axis]);
    return Vec3f(p + t * (q - p));
  };
  std::map<Edge, bool> visited;
  std::vector<std::vector<Vec3f>> loops;
  if (closed) closed->clear();
  // Open chains first (from an end: an edge with one link), then the closed loops.
  for (int pass = 0; pass < 2; ++pass) {
    for (const auto& [start, next] : links) {
      if (visited[start] || (pass == 0 && next.size() != 1)) continue;
      std::vector<Vec3f> loop;
      Edge prev{-1, -1}, cur = start;
      bool isClosed = false;
      while (true) {
        visited[cur] = true;
        loop.push_back(point(cur));
        const std::vector<Edge>& n = links[cur];
        Edge step{-1, -1};
        for (const Edge& e : n)
          if (e != prev && !visited[e]) step = e;
        if (step.first < 0) {
          isClosed = pass == 1;
          break;
        }
        prev = cur, cur = step;
      }
      loops.push_back(std::move(loop));
      if (closed) closed->push_back(isClosed);
    }
  }
  return loops;
}

}  // namespace simulcap
