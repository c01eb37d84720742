// Quality of the learned policy, through its public registration and
// parameters only (the registry, Trainable, the core's training world and
// episode loop): after a few seconds of training on a small fixture world it
// must beat the same model left untrained (lr 0) and a seeded random walk on
// the same val_seen episodes, by margins a model that ignores W or its
// training cannot reach.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "grid_houses.hpp"
#include "plugin_loader.hpp"
#include "scratch.hpp"
#include "test_context.hpp"
#include "training/training_world.hpp"
#include "world/objects.hpp"

namespace fs = std::filesystem;

namespace {

// Four houses, an episode per target and start node (24 per house); every
// 4th episode of each house is val_seen (24 in all).
std::shared_ptr<const mic::core::World> quality_world() {
  return mic::testing::grid_houses({"houseA", "houseB", "houseC", "houseD"}, {0, 1, 2, 3, 4, 5, 6, 7, 8},
                                   [](const std::string&, int k) { return k % 4 == 0 ? "val_seen" : "train"; });
}

// A small model trained for a few seconds on one thread; `untrained` keeps
// its initial weights (one update at learning rate 0), through the same path.
std::string learned_params(bool untrained) {
  const char* schedule = untrained ? "rounds: 1, updates: 1, warmup: 1, lr: 0.0" : "rounds: 3, updates: 200, warmup: 10, lr: 0.003";
  return std::string("{object_names: annotations, d_model: 32, heads: 2, layers: 1, text_layers: 1, dropout: 0.0, "
                     "glove: false, min_count: 1, batch_size: 16, weight_decay: 0.0, dagger_episodes: 0, ") +
         schedule + "}";
}

struct QualityFixture {
  std::shared_ptr<const mic::core::World> world = quality_world();
  mic::core::IndexAnnotations names{world->objects()};
  mic::testing::TestContext hli_ctx;

  // The policy `name` with `params` trained (when trainable) into its own
  // folder, then scored on val_seen through the core's episode loop.
  mic::NavMetrics train_and_score(const std::string& name, const std::string& params, const std::string& folder,
                                  std::uint64_t seed = 0) {
    mic::testing::TestContext ctx;
    ctx.model_dir_ = (mic::testing::process_scratch() / folder).string();
    ctx.annotations_ = &names;
    ctx.seed_ = seed;
    const auto& info = mic::testing::find_plugin(mic::PluginKind::Policy, name);
    ctx.grant_declared(info.descriptor, mic::testing::plugin_params(info, params));
    mic::core::TrainingOptions o;
    o.checkpoint_dir = ctx.model_dir_;
    o.config_json = "{\"quality\": \"" + folder + "\"}";
    o.seed = 7;
    o.device = "cpu";
    o.threads = 1;
    o.heldout_scans = 1;
    o.log = [](const std::string&) {};
    auto planners = [this] { return mic::core::PlannerChain{mic::testing::load_plugin<mic::Planner>("hli", "", hli_ctx)}; };
    mic::core::CellTrainingWorld training(world, planners, std::make_shared<mic::testing::GridRoomPerceiver>(), o);
    auto policy = mic::testing::load_plugin<mic::Policy>(name, params, ctx);
    if (auto* trainable = policy->as_trainable()) {
      trainable->train(training);
      policy = mic::testing::load_plugin<mic::Policy>(name, params, ctx);  // reloaded, as `mic run` loads it
    }
    return training.evaluate(policy, "val_seen");
  }
};

}  // namespace

TEST(LearnedQuality, TrainedBeatsUntrainedAndARandomWalkByAWideMargin) {
  QualityFixture f;
  const mic::NavMetrics trained = f.train_and_score("learned", learned_params(false), "trained");
  const mic::NavMetrics untrained = f.train_and_score("learned", learned_params(true), "untrained");
  double best_random = 0;
  for (std::uint64_t seed : {0, 1, 2})
    best_random = std::max(best_random, f.train_and_score("random", "", "random", seed).sr);
  ASSERT_EQ(trained.episodes, 24u);
  // Printed for the record of what the margins stand on.
  std::printf("val_seen SR: trained %.3f, untrained %.3f, best of 3 random walks %.3f (RGS trained %.3f)\n", trained.sr,
              untrained.sr, best_random, trained.rgs);
  // A policy blind to W ends at one node per start node, so it finds at most
  // one of the two or three targets asked for from there: SR about 1/3. At
  // main f19eabf the model finds 20 of 24 (SR 0.833) after 3 x 200 updates,
  // an untrained one none, random walks 3 at best (with the learning rate
  // forced to 0 in the trainer, "trained" finds none: the test fails).
  EXPECT_GE(trained.sr, 0.6) << "more than a policy that ignores W can find";
  EXPECT_GE(trained.sr, untrained.sr + 0.4) << "training must matter";
  EXPECT_GE(trained.sr, best_random + 0.4) << "W must matter";
  EXPECT_GE(trained.rgs, 0.5) << "and it grounds the object it was asked for";
}
