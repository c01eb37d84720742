// Linked into every mic_test program: caches that the code under test is
// given no folder for (World::load's default, `mic` children run without
// --cache-dir, plugins' caches) go to this process's scratch folder, not the
// build tree or ~/.cache/mic (issue 19). Children inherit the variable and
// share the folder. A MIC_CACHE_DIR set for the test (ctest's ENVIRONMENT,
// the caller's shell) is kept.
#include <cstdlib>

#include "scratch.hpp"

namespace {
const bool kCacheDirSet = [] {
  const char* given = std::getenv("MIC_CACHE_DIR");
  if (given && *given) return false;
  return ::setenv("MIC_CACHE_DIR", (mic::testing::process_scratch_path() / "cache").c_str(), 1) == 0;
}();
}  // namespace
