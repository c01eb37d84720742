// A PluginContext for tests: a data root, a cache folder, a seed and, when a
// test sets them, a language model, a demonstration selector and an oracle.
#pragma once

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "mic/mic.hpp"

namespace mic::testing {

class TestContext : public mic::PluginContext {
 public:
  explicit TestContext(std::filesystem::path data_root = MIC_TEST_DATA,
                       std::filesystem::path cache = std::filesystem::temp_directory_path() / "mic_test_cache")
      : data_root_(std::move(data_root)), cache_(std::move(cache)) {}

  std::string data_path(const std::string& path) const override {
    std::filesystem::path p(path);
    return (p.is_absolute() ? p : data_root_ / p).string();
  }
  std::string cache_dir() const override {
    std::filesystem::create_directories(cache_);
    return cache_.string();
  }
  std::uint64_t seed() const override { return seed_; }
  std::shared_ptr<mic::LanguageModel> language_model() override {
    if (!lm_) throw std::runtime_error("test context: no language model set");
    return lm_;
  }
  std::shared_ptr<mic::DemoSelector> demo_selector() override {
    if (!selector_) throw std::runtime_error("test context: no demonstration selector set");
    return selector_;
  }
  const mic::Oracle* oracle() const override { return oracle_; }

  std::filesystem::path data_root_;
  std::filesystem::path cache_;
  std::uint64_t seed_ = 0;
  std::shared_ptr<mic::LanguageModel> lm_;
  std::shared_ptr<mic::DemoSelector> selector_;
  const mic::Oracle* oracle_ = nullptr;
};

}  // namespace mic::testing
