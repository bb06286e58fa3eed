#pragma once
/// @file PlyIO.h
/// @brief Triangle meshes as PLY files through OpenMesh's PLY reader and writer.
///
/// The mesh goes through OpenMesh's importer/exporter interface straight into the flat
/// simulcap::TriMesh, never into a halfedge structure: vertex order and count are kept
/// exactly (non-manifold input is neither split nor dropped), which per-vertex data of
/// other artifacts (labels, skinning weights, tracking) rely on.

#include <filesystem>

#include "mesh/TriMesh.h"

namespace simulcap {

/// @brief Reads an ASCII or binary PLY: positions, optional vertex normals (nx, ny, nz)
/// and optional vertex colours (red, green, blue; uchar, or float in [0, 1]; alpha and
/// other properties are ignored). Faces with more than three vertices are fan-triangulated
/// (v0, vi, vi+1), which is exact for convex polygons; faces with fewer are rejected.
/// Throws InputError naming the file when it is missing, not a PLY, truncated or
/// malformed, a face index is out of range, or a position or normal is NaN/Inf.
/// Thread-safe (calls into OpenMesh's singleton reader are serialized).
TriMesh readPly(const std::filesystem::path& path);

/// @brief Writes a binary little-endian PLY atomically: float x, y, z, float nx, ny, nz
/// when the mesh has normals, uchar red, green, blue when it has colours, and faces as
/// "list uchar int vertex_indices". Throws std::invalid_argument if validateMesh() fails.
void writePly(const std::filesystem::path& path, const TriMesh& mesh);

}  // namespace simulcap
