#pragma once
/// Files for tests: a fresh scratch directory per test, and whole-file reads and writes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>

namespace warpcheck::test {

/// `<tmp>/warpcheck_<tag>_<pid>_<test name>`, emptied and created: unique per process and test,
/// so tests running in parallel (ctest -j) never share one.
inline std::filesystem::path scratchDirectory(std::string_view tag) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string test = info ? info->name() : "suite";
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      ("warpcheck_" + std::string(tag) + "_" + std::to_string(::getpid()) + "_" + test);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// The whole file as bytes; empty when it cannot be read (the test's comparison then fails).
inline std::string readText(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void writeText(const std::filesystem::path& file, std::string_view text) {
  std::ofstream(file, std::ios::binary) << text;
}

/// A fixture with a scratch directory per test, removed afterwards unless the test failed (then
/// it is kept for inspection).
class ScratchDirTest : public ::testing::Test {
 protected:
  explicit ScratchDirTest(std::string tag) : tag_(std::move(tag)) {}
  void SetUp() override { dir_ = scratchDirectory(tag_); }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  /// Writes `text` to `name` in the scratch directory and returns its path.
  std::string write(const std::string& name, std::string_view text) const {
    writeText(dir_ / name, text);
    return path(name);
  }

  std::filesystem::path dir_;

 private:
  std::string tag_;
};

}  // namespace warpcheck::test
