#pragma once
/// @file FileSink.h
/// @brief Where a writer of many files puts them: a plain folder or a stage's output
/// (StageOutput::sink()), so writers need not know about resumable stage folders.

#include <filesystem>
#include <functional>
#include <string>

namespace simulcap {

/// @brief Where a writer puts files: @c write gets a path relative to the sequence root
/// and a function that writes the content to a temporary path it is given; @c has tells
/// whether a file is already complete (for resuming).
struct FileSink {
  std::function<void(const std::string&, const std::function<void(const std::filesystem::path&)>&)>
      write;
  std::function<bool(const std::string&)> has;

  /// @brief Writes into @p dir (created if needed), one atomic file at a time.
  static FileSink folder(const std::filesystem::path& dir);
};

}  // namespace simulcap
