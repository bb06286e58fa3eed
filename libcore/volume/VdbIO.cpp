#include "volume/VdbIO.h"

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <mutex>
#include <set>
#include <stdexcept>

#include "base/Error.h"
#include "base/Files.h"

namespace simulcap {

namespace {

// Header layout of VDB file format 224 (OpenVDB 10): int64 magic, uint32 file version,
// uint32 library major and minor, char has-grid-offsets, then the UUID as 36 ASCII chars.
constexpr std::size_t kUuidOffset = 8 + 4 + 4 + 4 + 1;
constexpr std::size_t kUuidLength = 36;

std::uint64_t fnv1a(const std::string& bytes, std::size_t begin, std::uint64_t h) {
  for (std::size_t i = begin; i < bytes.size(); ++i) {
    h = (h ^ static_cast<unsigned char>(bytes[i])) * 0x100000001b3ull;
  }
  return h;
}

/// @brief Replaces the random UUID of a freshly written file by a hash of its contents.
/// Leaves the file as it is if the header is not laid out as expected.
void makeUuidDeterministic(const std::filesystem::path& file) {
  std::string bytes = readTextFile(file);
  if (bytes.size() < kUuidOffset + kUuidLength) return;
  std::int64_t magic = 0;
  std::memcpy(&magic, bytes.data(), sizeof magic);
  const char* uuid = bytes.data() + kUuidOffset;
  if (magic != openvdb::OPENVDB_MAGIC || uuid[8] != '-' || uuid[13] != '-' || uuid[18] != '-' ||
      uuid[23] != '-') {
    return;
  }
  const std::size_t rest = kUuidOffset + kUuidLength;
  const std::uint64_t a = fnv1a(bytes, rest, 0xcbf29ce484222325ull);
  const std::uint64_t b = fnv1a(bytes, rest, a ^ 0x9e3779b97f4a7c15ull);
  char hex[33];
  std::snprintf(hex, sizeof hex, "%016llx%016llx", static_cast<unsigned long long>(a),
                static_cast<unsigned long long>(b));
  const std::string h(hex);
  const std::string text = h.substr(0, 8) + "-" + h.substr(8, 4) + "-" + h.substr(12, 4) + "-" +
                           h.substr(16, 4) + "-" + h.substr(20, 12);
  std::fstream out(file, std::ios::in | std::ios::out | std::ios::binary);
  out.seekp(static_cast<std::streamoff>(kUuidOffset));
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!out.flush()) throw std::runtime_error("cannot rewrite the UUID of " + file.string());
}

/// @brief Reads length-checked values of a file, so that a cut or garbled file cannot
/// make us read past its end or allocate a garbage-sized string.
class BoundedReader {
 public:
  explicit BoundedReader(const std::filesystem::path& path)
      : in_(path, std::ios::binary), size_(std::filesystem::file_size(path)) {}
  std::uint64_t size() const { return size_; }
  std::uint64_t pos() { return static_cast<std::uint64_t>(in_.tellg()); }
  bool seek(std::uint64_t at) { return at <= size_ && in_.seekg(static_cast<std::streamoff>(at)); }
  bool skip(std::uint64_t n) { return seek(pos() + n); }
  template <class T>
  bool pod(T& v) {
    return pos() + sizeof(T) <= size_ && in_.read(reinterpret_cast<char*>(&v), sizeof(T));
  }
  bool str(std::string& s) {
    std::uint32_t n = 0;
    if (!pod(n) || pos() + n > size_) return false;
    s.resize(n);
    return n == 0 || static_cast<bool>(in_.read(s.data(), n));
  }

 private:
  std::ifstream in_;
  std::uint64_t size_;
};

/// @brief Walks the header, the file metadata and the grid descriptors of a VDB file
/// (format >= 222 with grid offsets, i.e. any file written by io::File) and throws
/// InputError when a length or a grid's extent reaches past the end of the file. OpenVDB
/// itself reads a truncated file's garbage sizes and allocates them.
void requireCompleteVdb(const std::filesystem::path& path) {
  BoundedReader r(path);
  auto corrupt = [&](const std::string& what) {
    return InputError(path, "corrupt or truncated VDB file (" + what + ")");
  };
  std::int64_t magic = 0;
  std::uint32_t version = 0, major = 0, minor = 0;
  char hasOffsets = 0;
  if (!r.pod(magic) || magic != openvdb::OPENVDB_MAGIC) throw InputError(path, "not a VDB file");
  if (!r.pod(version) || !r.pod(major) || !r.pod(minor) || !r.pod(hasOffsets)) {
    throw corrupt("short header");
  }
  if (version < openvdb::OPENVDB_FILE_VERSION_NODE_MASK_COMPRESSION || !hasOffsets) return;
  std::uint32_t count = 0;
  if (!r.skip(kUuidLength) || !r.pod(count)) throw corrupt("short header");
  for (std::uint32_t i = 0; i < count; ++i) {  // file metadata: name, type, sized value
    std::string name, type;
    std::uint32_t bytes = 0;
    if (!r.str(name) || !r.str(type) || !r.pod(bytes) || !r.skip(bytes)) {
      throw corrupt("file metadata");
    }
  }
  std::int32_t grids = 0;
  if (!r.pod(grids) || grids < 0) throw corrupt("grid count");
  for (std::int32_t i = 0; i < grids; ++i) {  // descriptor: names, then stream offsets
    std::string name, type, parent;
    std::int64_t gridPos = 0, blockPos = 0, endPos = 0;
    if (!r.str(name) || !r.str(type) || !r.str(parent) || !r.pod(gridPos) || !r.pod(blockPos) ||
        !r.pod(endPos)) {
      throw corrupt("descriptor of grid " + std::to_string(i));
    }
    if (gridPos < 0 || blockPos < gridPos || endPos < blockPos ||
        static_cast<std::uint64_t>(endPos) > r.size() || !r.seek(endPos)) {
      throw corrupt("grid '" + name + "' ends at byte " + std::to_string(endPos) + " of " +
                    std::to_string(r.size()));
    }
  }
}

std::string gridList(const VdbGrids& file) {
  std::string s;
  for (const auto& [name, grid] : file.grids) s += (s.empty() ? "" : ", ") + name;
  return s.empty() ? "none" : s;
}

}  // namespace

void initializeOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

void writeVdb(const std::filesystem::path& path, const openvdb::GridCPtrVec& grids,
              const openvdb::MetaMap& metadata) {
  std::set<std::string> names;
  for (const auto& grid : grids) {
    if (!grid) throw std::invalid_argument("writeVdb: null grid");
    if (grid->getName().empty()) throw std::invalid_argument("writeVdb: grid without a name");
    if (!names.insert(grid->getName()).second) {
      throw std::invalid_argument("writeVdb: duplicate grid name '" + grid->getName() + "'");
    }
  }
  initializeOpenVdb();
  writeFileAtomic(path, [&](const std::filesystem::path& tmp) {
    openvdb::io::File file(tmp.string());
    file.write(grids, metadata);
    file.close();
    makeUuidDeterministic(tmp);
  });
}

VdbGrids readVdb(const std::filesystem::path& path, const std::vector<std::string>& only) {
  requireFile(path, "VDB volume");
  initializeOpenVdb();
  VdbGrids result;
  result.path = path;
  requireCompleteVdb(path);
  try {
    openvdb::io::File file(path.string());
    file.open(/*delayLoad=*/false);
    if (only.empty()) {
      const openvdb::GridPtrVecPtr grids = file.getGrids();  // keep alive for the loop
      for (const openvdb::GridBase::Ptr& grid : *grids) {
        result.grids[grid->getName()] = grid;
      }
    } else {
      for (const std::string& name : only) {
        if (!file.hasGrid(name)) {
          for (auto it = file.beginName(); it != file.endName(); ++it) result.grids[*it] = nullptr;
          detail::throwMissingGrid(result, name);
        }
        result.grids[name] = file.readGrid(name);
      }
    }
    result.metadata = *file.getMetadata();
    file.close();
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path, std::string("corrupt VDB file (") + e.what() + ")");
  }
  return result;
}

namespace detail {

void throwMissingGrid(const VdbGrids& file, const std::string& name) {
  throw InputError(file.path, "grid '" + name + "' is missing (grids: " + gridList(file) + ")");
}

void throwGridType(const VdbGrids& file, const std::string& name,
                   const std::string& expectedValueType, const std::string& expectedGridType) {
  const openvdb::GridBase& grid = *file.grids.at(name);
  const bool sameValue = grid.valueType() == expectedValueType;
  throw InputError(file.path, "grid '" + name + "' is of type " +
                                  (sameValue ? grid.type() : grid.valueType()) + ", expected " +
                                  (sameValue ? expectedGridType : expectedValueType));
}

void throwMetadata(const VdbGrids& file, const std::string& key, const std::string& expectedType) {
  const openvdb::Metadata::ConstPtr meta = file.metadata[key];
  throw InputError(file.path, meta ? "metadata '" + key + "' is of type " + meta->typeName() +
                                         ", expected " + expectedType
                                   : "metadata '" + key + "' is missing");
}

}  // namespace detail

}  // namespace simulcap
