#include <gtest/gtest.h>

#include <filesystem>

#include "mic/base/io.hpp"

namespace fs = std::filesystem;

TEST(CommonIo, MissingFileNamesIt) {
  try {
    mic::base::read_json("/nonexistent/x.json");
    FAIL();
  } catch (const mic::base::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.json"), std::string::npos);
  }
}

TEST(CommonIo, AtomicWriteThenRead) {
  fs::path p = fs::temp_directory_path() / "mic_io_test" / "a.json";
  mic::base::write_atomic(p, "{\"a\": [1, 2]}");
  auto j = mic::base::read_json(p);
  EXPECT_EQ(j["a"][1], 2);
  EXPECT_THROW(mic::base::require(j, "b", nlohmann::json::value_t::array, p, "$"), mic::base::InputError);
  try {
    mic::base::require(j, "a", nlohmann::json::value_t::string, p, "$");
  } catch (const mic::base::InputError& e) {
    EXPECT_EQ(e.field(), "$.a");
    EXPECT_NE(std::string(e.what()).find("expected a string, found an array"), std::string::npos);
  }
  fs::remove_all(p.parent_path());
}
