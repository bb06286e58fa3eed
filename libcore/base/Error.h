#pragma once
/// @file Error.h
/// @brief The two error kinds every executable maps to exit codes (2 = bad input/usage).

#include <filesystem>
#include <stdexcept>
#include <string>

namespace simulcap {

/// @brief Bad input data: names the offending file and the problem. Exit code 2.
class InputError : public std::runtime_error {
 public:
  InputError(const std::filesystem::path& file, const std::string& problem)
      : std::runtime_error(file.string() + ": " + problem), file_(file), problem_(problem) {}
  const std::filesystem::path& file() const { return file_; }
  const std::string& problem() const { return problem_; }

 private:
  std::filesystem::path file_;
  std::string problem_;
};

/// @brief Bad command line or option value. Exit code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// @brief Exit codes shared by every simulcap executable.
enum ExitCode : int { kExitOk = 0, kExitFailure = 1, kExitBadInput = 2 };

}  // namespace simulcap
