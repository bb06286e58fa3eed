#pragma once
/// @file InputChecks.h
/// @brief Internal to libcore/eval: the argument checks every metric shares. Each throws
/// std::invalid_argument with "<function>: <problem>" (stages convert it to their errors).

#include "mesh/TriMesh.h"

#include <stdexcept>
#include <string>
#include <vector>

namespace simulcap::eval_detail {

/// @brief Throws unless every coordinate of @p points is finite (names the first bad index).
inline void requireFinite(const std::vector<Vec3f>& points, const char* function,
                          const char* what = "point") {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw std::invalid_argument(std::string(function) + ": " + what + " " + std::to_string(i) +
                                  " is not finite");
    }
  }
}

/// @brief Throws unless @p points is non-empty and finite.
inline void requirePoints(const std::vector<Vec3f>& points, const char* function,
                          const char* what = "point") {
  if (points.empty()) {
    throw std::invalid_argument(std::string(function) + ": empty " + what + " set");
  }
  requireFinite(points, function, what);
}

/// @brief Throws unless @p mesh has faces and passes validateMesh().
inline void requireMesh(const TriMesh& mesh, const char* function) {
  if (mesh.faces.empty()) {
    throw std::invalid_argument(std::string(function) + ": mesh has no faces");
  }
  const std::string problem = validateMesh(mesh);
  if (!problem.empty()) {
    throw std::invalid_argument(std::string(function) + ": invalid mesh: " + problem);
  }
}

}  // namespace simulcap::eval_detail
