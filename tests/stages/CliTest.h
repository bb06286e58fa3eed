#pragma once
// Helpers for end-to-end tests that run the real simulcap-<stage> executables.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace simulcap::test {

namespace fs = std::filesystem;

struct RunResult {
  int code = -1;
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

inline std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void writeAll(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

/// @brief A fresh folder per test, removed afterwards.
class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    tmp_ =
        fs::path(::testing::TempDir()) / ("simulcap_cli_" + std::string(info->test_suite_name()) +
                                          "_" + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(tmp_);
    fs::create_directories(tmp_);
  }
  void TearDown() override { fs::remove_all(tmp_); }

  /// @brief Runs build/bin/simulcap-<stage> with @p args (and optional env prefix).
  RunResult run(const std::string& stage, const std::vector<std::string>& args,
                const std::string& env = "") {
    std::string cmd = env.empty() ? "" : env + " ";
    cmd += "'" + std::string(SIMULCAP_BIN_DIR) + "/simulcap-" + stage + "'";
    for (const auto& a : args) cmd += " '" + a + "'";
    const fs::path errFile = tmp_ / ".stderr.txt";
    cmd += " 2>'" + errFile.string() + "'";
    RunResult r;
    FILE* pipe = ::popen(cmd.c_str(), "r");
    if (!pipe) return r;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) r.out.append(buf, n);
    const int status = ::pclose(pipe);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.err = readAll(errFile);
    fs::remove(errFile);
    return r;
  }

  fs::path tmp_;

 public:
  /// @brief Every path below @p dir, relative (to see that nothing else was written).
  static std::set<std::string> listing(const fs::path& dir) {
    std::set<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      out.insert(fs::relative(e.path(), dir).string());
    }
    return out;
  }
};

/// @brief Expects exit code 2 and a message naming @p file and containing @p problem.
#define EXPECT_BAD_INPUT(result, file, problem)                                                  \
  do {                                                                                           \
    const auto& r_ = (result);                                                                   \
    EXPECT_EQ(r_.code, 2) << r_.err;                                                             \
    EXPECT_NE(r_.err.find(file), std::string::npos) << "no \"" << (file) << "\" in: " << r_.err; \
    EXPECT_NE(r_.err.find(problem), std::string::npos)                                           \
        << "no \"" << (problem) << "\" in: " << r_.err;                                          \
  } while (0)

}  // namespace simulcap::test
