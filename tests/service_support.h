#pragma once
// Helpers shared by the API and service suites: files, a temporary directory, and the paper's
// example at full and small size (20 knots, 3 terrain samples: ~2 s to solve).

#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace rlc::test_support {

inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

inline void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

inline nlohmann::json PaperProblem() {
  return nlohmann::json::parse(ReadText(std::string(RLC_SOURCE_DIR) + "/examples/compass_gait_robust.json"));
}

inline nlohmann::json SmallProblem(int knots = 20) {
  nlohmann::json problem = PaperProblem();
  problem["transcription"]["knots"] = knots;
  problem["terrain"]["samples"]["count"] = 3;
  return problem;
}

// Small problems that differ by their knots, each of which solves. Not N = 21: with K = 3 it is
// infeasible under the reference BLAS that a fresh Debian 12 installs (it solves under OpenBLAS):
// Ipopt's path there turns on rounding.
inline nlohmann::json DistinctSmallProblem(int i) {
  constexpr int kKnots[] = {18, 19, 20, 22};
  return SmallProblem(kKnots[i % 4]);
}

// A directory removed with everything in it at the end of the test.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "rlc_test") {
    std::string pattern = ::testing::TempDir() + "/" + prefix + "_XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace rlc::test_support
