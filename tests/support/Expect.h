#pragma once
/// @brief Shared test helpers: raw file bytes and InputError expectations.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "base/Error.h"

namespace simulcap::test {

inline void writeBytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

inline std::string readBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// @brief Runs @p f, expects an InputError whose message names @p file and contains
/// @p problem, and returns the message.
template <class F>
std::string expectInputError(F&& f, const std::filesystem::path& file,
                             const std::string& problem = "") {
  try {
    f();
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file.string()), std::string::npos) << what;
    EXPECT_NE(what.find(problem), std::string::npos) << what;
    return what;
  }
  ADD_FAILURE() << "no InputError for " << file;
  return {};
}

}  // namespace simulcap::test
