#pragma once
/// @file VdbIO.h
/// @brief OpenVDB `.vdb` files (tsdf.vdb, parsing.vdb): named grids plus file-level
/// metadata, validated on read, atomic and byte-for-byte deterministic on write.
///
/// OpenVDB stamps every file with a random UUID; writeVdb() replaces it by one derived
/// from the file's contents, so the same grids always give the same bytes (resumed and
/// uninterrupted runs must produce identical artifacts).

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <openvdb/Grid.h>
#include <openvdb/MetaMap.h>

namespace simulcap {

/// @brief The grids of one .vdb file by name, its file-level metadata, and the file it
/// came from (for error messages).
struct VdbGrids {
  std::filesystem::path path;
  std::map<std::string, openvdb::GridBase::Ptr> grids;
  openvdb::MetaMap metadata;
};

/// @brief Calls openvdb::initialize() once per process (thread-safe). readVdb()/writeVdb()
/// call it; code that registers its own types or reads through OpenVDB directly may too.
void initializeOpenVdb();

/// @brief Writes @p grids (non-empty, unique names) and @p metadata atomically, with
/// OpenVDB's default compression and a content-derived UUID. Throws std::invalid_argument
/// for a null grid or an empty or duplicate name.
void writeVdb(const std::filesystem::path& path, const openvdb::GridCPtrVec& grids,
              const openvdb::MetaMap& metadata = openvdb::MetaMap());

/// @brief Reads every grid of @p path, or only the grids named in @p only. Throws
/// InputError naming the file when it is missing, not a VDB file, corrupt or truncated,
/// or lacks a grid of @p only.
VdbGrids readVdb(const std::filesystem::path& path, const std::vector<std::string>& only = {});

/// @brief Grid @p name of @p file as GridT (e.g. openvdb::FloatGrid). Throws InputError
/// naming the file when the grid is missing (listing those present) or of another type.
template <class GridT>
typename GridT::Ptr requireGrid(const VdbGrids& file, const std::string& name);

/// @brief Reads only grid @p name of @p path as GridT; errors as readVdb/requireGrid.
template <class GridT>
typename GridT::Ptr readVdbGrid(const std::filesystem::path& path, const std::string& name) {
  return requireGrid<GridT>(readVdb(path, {name}), name);
}

/// @brief File-level metadata @p key of @p file as T (std::string, float, double, int32_t,
/// int64_t, bool, openvdb::Vec3s, ...). Throws InputError naming the file when the key is
/// missing or holds another type.
template <class T>
T requireMetadata(const VdbGrids& file, const std::string& key);

// ---- implementation details of the templates -----------------------------------------

namespace detail {
/// @brief Throws InputError: grid @p name is missing from @p file.
[[noreturn]] void throwMissingGrid(const VdbGrids& file, const std::string& name);
/// @brief Throws InputError: grid @p name of @p file is not of the expected type.
[[noreturn]] void throwGridType(const VdbGrids& file, const std::string& name,
                                const std::string& expectedValueType,
                                const std::string& expectedGridType);
/// @brief Throws InputError: metadata @p key of @p file is missing or of another type.
[[noreturn]] void throwMetadata(const VdbGrids& file, const std::string& key,
                                const std::string& expectedType);
}  // namespace detail

template <class GridT>
typename GridT::Ptr requireGrid(const VdbGrids& file, const std::string& name) {
  const auto it = file.grids.find(name);
  if (it == file.grids.end() || !it->second) detail::throwMissingGrid(file, name);
  typename GridT::Ptr grid = openvdb::gridPtrCast<GridT>(it->second);
  if (!grid) {
    detail::throwGridType(file, name, openvdb::typeNameAsString<typename GridT::ValueType>(),
                          GridT::gridType());
  }
  return grid;
}

template <class T>
T requireMetadata(const VdbGrids& file, const std::string& key) {
  const auto meta = file.metadata.getMetadata<openvdb::TypedMetadata<T>>(key);
  if (!meta) detail::throwMetadata(file, key, openvdb::TypedMetadata<T>::staticTypeName());
  return meta->value();
}

}  // namespace simulcap
