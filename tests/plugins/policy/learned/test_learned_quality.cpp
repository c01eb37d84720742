// Quality of the learned policy, through its public registration and
// parameters only (the registry, Trainable, the core's training world and
// episode loop): after a few seconds of training on a small fixture world it
// must beat the same model left untrained (lr 0) and a seeded random walk on
// the same val_seen episodes, by margins a model that ignores W or its
// training cannot reach.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "plugin_loader.hpp"
#include "scratch.hpp"
#include "test_context.hpp"
#include "training/training_world.hpp"
#include "world/objects.hpp"

namespace fs = std::filesystem;
using mic::core::Episode;

namespace {

// Four houses, each a 3x3 grid 2 m apart with the same room at each node;
// three named targets, each seen only from its own node; an episode per
// target and start node (24 per house). Every 4th episode is val_seen.
const char* const kRooms[] = {"kitchen", "bedroom", "bathroom", "hallway", "office", "lounge", "laundry", "garage", "porch"};
struct Target {
  int node;
  int obj_id;
  const char* name;
};
const Target kTargets[] = {{8, 21, "red mug"}, {2, 22, "blue towel"}, {6, 23, "wooden chair"}};

class RoomPerceiver : public mic::Perceiver {
 public:
  mic::Perception perceive(const mic::Observation& obs) const override {
    mic::Perception p;
    p.room = kRooms[obs.viewpoint.back() - '0'];
    p.room_score = 1.0;
    return p;
  }
};

std::shared_ptr<const mic::core::World> quality_world() {
  std::map<std::string, std::shared_ptr<const mic::core::Scan>> scans;
  std::map<std::string, std::vector<Episode>> splits;
  mic::core::ObjectIndex objects;
  int k = 0;
  for (const std::string scan : {"houseA", "houseB", "houseC", "houseD"}) {
    std::vector<std::string> ids;
    std::vector<mic::core::Position> pos;
    std::vector<std::pair<int, int>> edges;
    for (int i = 0; i < 9; ++i) {
      ids.push_back(scan + "_n" + std::to_string(i));
      pos.push_back({2.0 * (i % 3), 2.0 * (i / 3), 0});
      if (i % 3 < 2) edges.push_back({i, i + 1});
      if (i < 6) edges.push_back({i, i + 3});
    }
    auto s = std::make_shared<mic::core::Scan>(mic::core::NavGraph::from_edges(scan, ids, pos, edges));
    for (int i = 0; i < 9; ++i) {
      std::vector<mic::core::AnnotatedObject> here = {{{200 + i, {13}, {{0, 0, 40, 40}}}, "plain lamp"}};
      for (const auto& t : kTargets)
        if (t.node == i) here.push_back({{t.obj_id, {14, 15}, {{10, 10, 200, 150}, {0, 0, 20, 20}}}, t.name});
      objects.add(scan, ids[i], here);
    }
    for (const auto& t : kTargets) {
      for (int start = 0; start < 9; ++start) {
        if (start == t.node) continue;
        Episode e;
        e.scan = scan;
        e.id = std::to_string(k) + "_" + std::to_string(t.obj_id);
        e.instr_id = e.id + "_0";
        for (int v : s->paths.path(start, t.node)) e.path.push_back(ids[v]);
        e.obj_id = t.obj_id;
        e.instruction = std::string("Go to the ") + kRooms[t.node] + " and bring me the " + t.name;
        splits[k % 4 == 0 ? "val_seen" : "train"].push_back(e);
        ++k;
      }
    }
    scans[scan] = s;
  }
  return std::make_shared<mic::core::World>(std::move(scans), std::move(splits), std::move(objects));
}

// A small model trained for a few seconds on one thread.
std::string learned_params(double lr) {
  return "{object_names: annotations, d_model: 32, heads: 2, layers: 1, text_layers: 1, dropout: 0.0, glove: false, "
         "min_count: 1, rounds: 2, updates: 150, warmup: 10, batch_size: 16, lr: " +
         std::to_string(lr) + ", weight_decay: 0.0, dagger_episodes: 0}";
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
    mic::core::CellTrainingWorld training(world, planners, std::make_shared<RoomPerceiver>(), o);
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
  const mic::NavMetrics trained = f.train_and_score("learned", learned_params(0.003), "trained");
  const mic::NavMetrics untrained = f.train_and_score("learned", learned_params(0.0), "untrained");
  double best_random = 0;
  for (std::uint64_t seed : {0, 1, 2})
    best_random = std::max(best_random, f.train_and_score("random", "", "random", seed).sr);
  ASSERT_EQ(trained.episodes, 24u);
  // Printed for the record of what the margins stand on.
  std::printf("val_seen SR: trained %.3f, untrained %.3f, best of 3 random walks %.3f (RGS trained %.3f)\n", trained.sr,
              untrained.sr, best_random, trained.rgs);
  EXPECT_GE(trained.sr, 0.75) << "a trained model finds most targets of houses it has seen";
  EXPECT_GE(trained.sr, untrained.sr + 0.4) << "training must matter";
  EXPECT_GE(trained.sr, best_random + 0.4) << "W must matter";
  EXPECT_GE(trained.rgs, 0.5) << "and it grounds the object it was asked for";
}
