// Fine-tuning the duet policy with DUET's recipe (plugins/policy/duet/trainer.hpp)
// on the CPU: the small config on three grid houses. The loss goes down, the
// folder holds the files `mic run` reloads, a fresh instance acts with the
// best model, an interrupted run resumes to the same losses, the time budget
// holds, and a cell with a finished checkpoint is not trainable.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "duet_fixture.hpp"
#include "error_of.hpp"

namespace {

namespace fs = std::filesystem;
using mic::testing::duet::Fixture;
using mic::testing::duet::read_json_file;

// Teacher forcing (DUET's train_alg imitation: its loss is comparable from
// one iteration to the next, DAgger's depends on where sampling leads), with
// DUET's feat_dropout, AdamW and clip, a learning rate for a tiny model and a
// short schedule.
const std::string kRecipe = "train_alg: imitation, lr: 0.001, batch_size: 4, log_every: 8, val_episodes: 4";

double interval_loss(const nlohmann::json& record) { return record.at("loss_mean").get<double>(); }

TEST(DuetTraining, FineTuningLowersTheLossAndAFreshInstanceActsWithTheBestModel) {
  Fixture f("lowers");
  auto policy = mic::testing::load_plugin<mic::Policy>("duet", f.params(kRecipe + ", iters: 48"), f.ctx);
  mic::Trainable* trainable = policy->as_trainable();
  ASSERT_NE(trainable, nullptr);
  EXPECT_FALSE(trainable->has_model());
  auto world = f.training(f.ctx.model_dir());
  auto first = world->start("val_seen", world->episodes("val_seen").front());
  EXPECT_NE(mic::testing::error_of([&] { policy->begin_episode(first->view(), first->instruction()); })
                .find("no finished model"),
            std::string::npos);

  trainable->train(*world);
  const nlohmann::json history = read_json_file(fs::path(f.ctx.model_dir()) / "history.json");
  ASSERT_EQ(history.size(), 6u);
  std::string curve;
  for (const auto& r : history) curve += " " + std::to_string(interval_loss(r));
  std::cerr << "duet smoke fine-tuning, mean loss per 8 iterations:" << curve << "\n";
  EXPECT_EQ(history[0].at("loss").size(), 8u);  // one teacher rollout per iteration
  EXPECT_EQ(history[0].at("IL_loss").size(), 8u);
  EXPECT_LT(interval_loss(history.back()), 0.7 * interval_loss(history.front())) << curve;
  for (const char* file : {"best.safetensors", "finished.json", "progress.json", "config.json"})
    EXPECT_TRUE(fs::is_regular_file(fs::path(f.ctx.model_dir()) / file)) << file;
  EXPECT_TRUE(trainable->has_model());

  // A fresh instance finds the finished model and acts with it through the episode loop.
  auto fresh = mic::testing::load_plugin<mic::Policy>("duet", f.params(kRecipe + ", iters: 48"), f.ctx);
  EXPECT_TRUE(fresh->as_trainable()->has_model());
  const mic::NavMetrics m = world->evaluate(fresh, "val_seen");
  EXPECT_EQ(m.episodes, world->episodes("val_seen").size());
  const nlohmann::json finished = read_json_file(fs::path(f.ctx.model_dir()) / "finished.json");
  EXPECT_EQ(finished.at("iterations").get<int>(), 48);
}

TEST(DuetTraining, AnInterruptedRunResumesToTheSameLosses) {
  Fixture f("resume");
  const fs::path whole = f.dir / "whole", parts = f.dir / "parts";
  auto run = [&](const fs::path& dir, int iters) {
    mic::testing::duet::DuetContext ctx(dir, nullptr);
    auto policy = mic::testing::load_plugin<mic::Policy>("duet", f.params("lr: 0.001, log_every: 4, val_episodes: 2, "
                                                                          "iters: " + std::to_string(iters)), ctx);
    policy->as_trainable()->train(*f.training(dir));
  };
  run(whole, 8);
  run(parts, 4);
  fs::remove(parts / "finished.json");  // as if stopped after iteration 4
  run(parts, 8);
  const nlohmann::json a = read_json_file(whole / "history.json"), b = read_json_file(parts / "history.json");
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  // DAgger (the default): per iteration a teacher rollout (x ml_weight) and a sampled one.
  EXPECT_EQ(a[1].at("IL_loss").size(), 8u);
  EXPECT_EQ(a[1].at("batch_ids"), b[1].at("batch_ids"));
  for (std::size_t k = 0; k < a[1].at("loss").size(); ++k)
    EXPECT_NEAR(a[1]["loss"][k].get<double>(), b[1]["loss"][k].get<double>(), 1e-5) << k;
}

TEST(DuetTraining, NoIntervalStartsPastTheTimeBudget) {
  Fixture f("budget");
  auto policy = mic::testing::load_plugin<mic::Policy>(
      "duet", f.params("train_alg: imitation, log_every: 2, iters: 8, val_episodes: 1, budget_minutes: 0.000001"), f.ctx);
  policy->as_trainable()->train(*f.training(f.ctx.model_dir()));
  const nlohmann::json finished = read_json_file(fs::path(f.ctx.model_dir()) / "finished.json");
  EXPECT_EQ(finished.at("iterations").get<int>(), 2);  // the first interval, then none would end in time
  EXPECT_TRUE(policy->as_trainable()->has_model());
}

TEST(DuetTraining, ACellWithACheckpointIsEvaluatedNotTrained) {
  Fixture f("checkpoint");
  {
    auto policy = mic::testing::load_plugin<mic::Policy>("duet", f.params("iters: 0"), f.ctx);
    policy->as_trainable()->train(*f.training(f.ctx.model_dir()));  // no iteration: the initial weights
  }
  const std::string weights = (fs::path(f.ctx.model_dir()) / "best.safetensors").string();
  mic::testing::duet::DuetContext no_folder("", nullptr);
  auto fixed = mic::testing::load_plugin<mic::Policy>("duet", f.params("checkpoint: " + weights), no_folder);
  EXPECT_TRUE(fixed->as_trainable()->has_model());
  EXPECT_NE(mic::testing::error_of([&] { fixed->as_trainable()->train(*f.training(f.dir / "other")); })
                .find("not fine-tuned"),
            std::string::npos);
  // The descriptor's rule: trainable only without a checkpoint.
  const auto& info = mic::testing::find_plugin(mic::PluginKind::Policy, "duet", mic::testing::plugin_dir());
  EXPECT_TRUE(info.descriptor.capabilities_for(mic::testing::plugin_params(info, "")) & mic::kTrainable);
  EXPECT_FALSE(info.descriptor.capabilities_for(mic::testing::plugin_params(info, "{checkpoint: " + weights + "}")) &
               mic::kTrainable);
}

TEST(DuetTraining, BadFineTuningParametersAreRefusedByName) {
  Fixture f("bad");
  for (const auto& [params, name] : std::vector<std::pair<std::string, std::string>>{
           {"train_alg: rl", "train_alg"}, {"dagger_sample: greedy", "dagger_sample"},
           {"select_on: val_unseen", "select_on"}, {"feat_dropout: 1.0", "feat_dropout"}})
    EXPECT_NE(mic::testing::error_of([&] { mic::testing::load_plugin<mic::Policy>("duet", f.params(params), f.ctx); })
                  .find("'" + name + "'"),
              std::string::npos)
        << params;
  // init is read when fine-tuning starts (a finished model needs it no more).
  auto policy = mic::testing::load_plugin<mic::Policy>("duet", f.params("init: /nonexistent/w.safetensors"), f.ctx);
  const std::string missing = mic::testing::error_of([&] { policy->as_trainable()->train(*f.training(f.dir / "m")); });
  EXPECT_NE(missing.find("'init'"), std::string::npos) << missing;
  EXPECT_NE(missing.find("/nonexistent/w.safetensors"), std::string::npos) << missing;
}

}  // namespace
