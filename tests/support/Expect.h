#pragma once
/// @brief Shared test helpers: raw file bytes and InputError expectations.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <cstring>
#include <vector>

#include "base/Error.h"
#include "mesh/TriMesh.h"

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

/// @brief Expects @p a and @p b to hold the same points bit for bit (e.g. a simulation
/// run on 1 and on 2 threads), naming the first index that differs.
inline void expectBitIdentical(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(std::memcmp(a[i].data(), b[i].data(), sizeof(float) * 3), 0) << "point " << i;
  }
}

}  // namespace simulcap::test
