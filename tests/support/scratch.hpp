// A per-process scratch folder: ctest runs each test in its own process and
// may run tests (and other build folders' copies of them) at once, so each
// process writes under its own folder in the system's temporary folder
// (never the source or build tree), removed when the test program ends.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace mic::testing {

// The folder's path, its removal at the end registered; not created (a
// program that only lists its tests leaves nothing behind).
inline const std::filesystem::path& process_scratch_path() {
  struct Cleanup : ::testing::Environment {
    explicit Cleanup(std::filesystem::path d) : dir(std::move(d)) {}
    void TearDown() override {
      std::error_code ec;
      std::filesystem::remove_all(dir, ec);
    }
    std::filesystem::path dir;
  };
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("mic_test_" + std::to_string(::getpid()));
    ::testing::AddGlobalTestEnvironment(new Cleanup(d));  // gtest owns it
    return d;
  }();
  return dir;
}

inline std::filesystem::path process_scratch() {
  std::filesystem::create_directories(process_scratch_path());
  return process_scratch_path();
}

}  // namespace mic::testing
