#pragma once
/// @file Files.h
/// @brief Atomic file writes and input-file checks.
///
/// Every artifact is written under a temporary name in the destination folder and then
/// renamed, so a reader (or make) never sees a half-written file.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace simulcap {

namespace fs = std::filesystem;

/// @brief Temporary sibling of @p path that keeps its extension (OpenCV and OpenEXR pick
/// the format from it): "dir/.name.tmp<pid>.ext".
fs::path temporarySibling(const fs::path& path);

/// @brief Calls @p writer with a temporary path next to @p path, then renames it onto
/// @p path. On any exception the temporary file is removed and @p path is untouched.
void writeFileAtomic(const fs::path& path, const std::function<void(const fs::path&)>& writer);

/// @brief Writes @p text to @p path (not atomic: use inside a writeFileAtomic writer).
void writeTextFile(const fs::path& path, const std::string& text);

/// @brief Atomically writes @p text to @p path.
void writeTextAtomic(const fs::path& path, const std::string& text);

/// @brief Reads a whole file; throws InputError naming it when missing or unreadable.
std::string readTextFile(const fs::path& path);

/// @brief Atomically writes @p values as a binary float file: the count (uint64), then the
/// floats (little-endian, as in memory). For per-frame state checkpoints.
void writeFloatFile(const fs::path& path, const std::vector<float>& values);

/// @brief Reads a writeFloatFile file; throws InputError naming it when corrupt or truncated.
std::vector<float> readFloatFile(const fs::path& path);

/// @brief Throws InputError unless @p path is an existing regular file.
void requireFile(const fs::path& path, const std::string& what);

/// @brief Throws InputError unless @p path is an existing directory.
void requireDirectory(const fs::path& path, const std::string& what);

/// @brief printf-style frame file name: frameFileName(12, ".png") == "000012.png".
std::string frameFileName(int index, const std::string& extension);

}  // namespace simulcap
