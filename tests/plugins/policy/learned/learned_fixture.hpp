// The learned policy's test fixture: a fixture world of three small houses
// (3x3 grids, grid_houses.hpp), the context the core offers the policy, a
// tiny model that trains in seconds on one CPU thread, and a helper that
// steps two policies side by side.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "grid_houses.hpp"
#include "plugin_loader.hpp"
#include "scratch.hpp"
#include "training/training_world.hpp"
#include "world/objects.hpp"

namespace mic::testing::learned {

namespace fs = std::filesystem;
using mic::core::Episode;

// Three houses; val_seen: every third episode of scanA (a seen house).
inline std::shared_ptr<const mic::core::World> fixture_world() {
  return mic::testing::grid_houses({"scanA", "scanB", "scanC"}, {0, 4, 1, 3}, [](const std::string& scan, int k) {
    return scan == "scanA" && k % 3 == 0 ? "val_seen" : "train";
  });
}

// What the core offers the policy: its model folder, the action limit and,
// when `names` is set, the annotations accessor.
class LearnedContext : public mic::PluginContext {
 public:
  LearnedContext(fs::path model_dir, const mic::Annotations* names) : model_dir_(std::move(model_dir)), names_(names) {}
  std::string data_path(const std::string& path) const override { return (fs::path(MIC_TEST_DATA) / path).string(); }
  std::string cache_dir() const override { return (mic::testing::process_scratch() / "cache").string(); }
  std::uint64_t seed() const override { return 0; }
  int max_actions() const override { return 15; }
  std::string model_dir() const override { return model_dir_.string(); }
  std::shared_ptr<mic::LanguageModel> language_model() override { throw std::runtime_error("no language model"); }
  std::shared_ptr<mic::DemoSelector> demo_selector() override { throw std::runtime_error("no demo selector"); }
  const mic::Oracle* oracle() const override { return nullptr; }
  const mic::Annotations* annotations() const override { return names_; }

 private:
  fs::path model_dir_;
  const mic::Annotations* names_;
};

inline const char* const kTinyModel =
    "{object_names: annotations, d_model: 32, heads: 2, layers: 1, text_layers: 1, dropout: 0.0, glove: false, "
    "min_count: 1, rounds: 3, updates: 60, warmup: 10, batch_size: 8, lr: 0.003, dagger_episodes: 0}";

struct Fixture {
  std::shared_ptr<const mic::core::World> world = fixture_world();
  mic::core::IndexAnnotations names{world->objects()};
  fs::path dir;
  LearnedContext ctx;
  std::vector<std::string> log;

  explicit Fixture(const std::string& name)
      : dir(fs::temp_directory_path() / ("mic_test_learned_" + name + "_" + std::to_string(::getpid()))),
        ctx(dir, &names) {
    fs::remove_all(dir);
  }
  ~Fixture() { fs::remove_all(dir); }

  std::unique_ptr<mic::core::CellTrainingWorld> training(const std::string& config = "{}",
                                                         std::function<void(const std::string&)> on_log = {}) {
    mic::core::TrainingOptions o;
    o.checkpoint_dir = dir;
    o.config_json = config;
    o.seed = 7;
    o.device = "cpu";
    o.threads = 1;
    o.heldout_scans = 1;
    o.log = on_log ? on_log : [this](const std::string& line) { log.push_back(line); };
    auto planners = [] { return mic::core::PlannerChain{mic::testing::load_plugin<mic::Planner>("hli", "", hli_context())}; };
    return std::make_unique<mic::core::CellTrainingWorld>(world, planners, std::make_shared<mic::testing::GridRoomPerceiver>(), o);
  }
  static LearnedContext& hli_context() {
    static LearnedContext c("", nullptr);
    return c;
  }

  std::shared_ptr<mic::Policy> policy(const std::string& params = kTinyModel) {
    return mic::testing::load_plugin<mic::Policy>("learned", params, ctx);
  }
};

inline nlohmann::json read_history(const fs::path& dir) {
  std::ifstream in(dir / "history.json");
  return nlohmann::json::parse(in);
}

// Every action of `a` and `b` on the val_seen episodes, fed the same inputs.
inline std::vector<std::string> actions(mic::core::CellTrainingWorld& world, mic::Policy& a, mic::Policy* b = nullptr) {
  std::vector<std::string> out;
  auto text = [](const mic::Action& act) {
    return act.kind == mic::Action::Kind::Stop ? "stop:" + std::to_string(act.obj_id) : act.viewpoint;
  };
  for (const auto& id : world.episodes("val_seen")) {
    auto ep = world.start("val_seen", id);
    a.begin_episode(ep->view(), ep->instruction());
    if (b) b->begin_episode(ep->view(), ep->instruction());
    while (!ep->done()) {
      const mic::Action act = a.act(ep->observation(), ep->perception(), ep->instruction());
      if (b) {
        EXPECT_EQ(text(act), text(b->act(ep->observation(), ep->perception(), ep->instruction()))) << id;
      }
      out.push_back(text(act));
      ep->step(act);
    }
  }
  return out;
}

}  // namespace mic::testing::learned
