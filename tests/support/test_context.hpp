// A PluginContext for tests: a data root, a cache folder (default: this
// process's scratch folder), a seed, an action
// limit and, when a test sets them, a language model, a demonstration
// selector, an oracle and the object annotations.
//
// Capability-tied accessors answer as the core's context does, by `granted_`:
// language_model() / demo_selector() throw naming the capability when it is
// not granted, oracle() / annotations() return nullptr. By default every
// capability is granted (a test sets only what it needs); grant_declared()
// grants exactly what a plugin's descriptor declares for its validated
// parameters, as the core does, so a test can check what a plugin gets
// through the real loader path:
//
//   const auto& info = mic::testing::find_plugin(mic::PluginKind::Policy, "explorer");
//   const auto params = mic::testing::plugin_params(info, "{object_names: none}");
//   ctx.grant_declared(info.descriptor, params);  // annotations() is now nullptr
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <tuple>
#include <stdexcept>
#include <string>

#include "mic/defaults.hpp"
#include "mic/mic.hpp"
#include "scratch.hpp"

namespace mic::testing {

inline constexpr unsigned kAllCapabilities = mic::kReadsOracle | mic::kReadsAnnotations | mic::kTrainable |
                                             mic::kNeedsLanguageModel | mic::kNeedsDemoSelector;

// Annotated names a test sets: object_name() answers "" for any other object.
class MapAnnotations : public mic::Annotations {
 public:
  void set(const std::string& scan, const std::string& viewpoint, int obj_id, std::string name) {
    names_[{scan, viewpoint, obj_id}] = std::move(name);
  }
  std::string object_name(const std::string& scan, const std::string& viewpoint, int obj_id) const override {
    auto it = names_.find({scan, viewpoint, obj_id});
    return it == names_.end() ? "" : it->second;
  }

 private:
  std::map<std::tuple<std::string, std::string, int>, std::string> names_;
};

class TestContext : public mic::PluginContext {
 public:
  explicit TestContext(std::filesystem::path data_root = MIC_TEST_DATA,
                       std::filesystem::path cache = process_scratch() / "cache")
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
  int max_actions() const override { return max_actions_; }
  std::string model_dir() const override { return granted(mic::kTrainable) ? model_dir_ : ""; }
  std::shared_ptr<mic::LanguageModel> language_model() override {
    if (!granted(mic::kNeedsLanguageModel))
      throw std::runtime_error("test context: language_model() asked for without kNeedsLanguageModel");
    if (!lm_) throw std::runtime_error("test context: no language model set");
    return lm_;
  }
  std::shared_ptr<mic::DemoSelector> demo_selector() override {
    if (!granted(mic::kNeedsDemoSelector))
      throw std::runtime_error("test context: demo_selector() asked for without kNeedsDemoSelector");
    if (!selector_) throw std::runtime_error("test context: no demonstration selector set");
    return selector_;
  }
  const mic::Oracle* oracle() const override { return granted(mic::kReadsOracle) ? oracle_ : nullptr; }
  const mic::Annotations* annotations() const override {
    return granted(mic::kReadsAnnotations) ? annotations_ : nullptr;
  }

  bool granted(unsigned capability) const { return (granted_ & capability) == capability; }
  // Grants what `descriptor` declares for `params` (validated), nothing else.
  void grant_declared(const mic::PluginDescriptor& descriptor, const mic::Params& params) {
    granted_ = descriptor.capabilities_for(params);
  }

  std::filesystem::path data_root_;
  std::filesystem::path cache_;
  std::uint64_t seed_ = 0;
  int max_actions_ = mic::defaults::kMaxActions;
  std::string model_dir_;
  unsigned granted_ = kAllCapabilities;
  std::shared_ptr<mic::LanguageModel> lm_;
  std::shared_ptr<mic::DemoSelector> selector_;
  const mic::Oracle* oracle_ = nullptr;
  const mic::Annotations* annotations_ = nullptr;
};

}  // namespace mic::testing
