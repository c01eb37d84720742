// core/training through the real path: `mic train` and `mic run`'s model
// preparer as users run them (child processes), on the fixture world with a
// train split and the trainable fixture policy (test-walker: training writes
// steps.txt = trained_steps into its model folder; a folder holding it is a
// finished model, whose steps replace the configured ones). Seconds in all.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "mic/base/io.hpp"
#include "run_command.hpp"
#include "runner/experiment.hpp"
#include "runner_test_support.hpp"
#include "training/train_cell.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using mic::testing::mic;
using mic::testing::write_file;

// Configured: 3 moves; a trained model: 1 move. Which one acted tells
// whether the model folder was loaded.
constexpr int kTrainedSteps = 1;
const std::string kTrainable = "{name: test-walker, params: {trainable: true, steps: 3, trained_steps: 1}}";

std::string text(const fs::path& f) { return fs::exists(f) ? mic::base::read_text(f) : "(no file " + f.string() + ")"; }

// The fixture world has one scan: its files hold out none (training.heldout_scans: 0).
fs::path write_experiment(const fs::path& dir, const std::string& body, const std::string& name = "exp.yaml") {
  const fs::path file = dir / name;
  write_file(file, mic::testing::fixture_header(dir) + "training: {heldout_scans: 0}\n" + body);
  return file;
}

mic::core::Experiment load(const fs::path& file) {
  static mic::core::PluginRegistry registry;
  return mic::core::load_experiment(file, registry, {});
}

// `mic train FILE --cache-dir DIR/cache ARGS...`
int train(const fs::path& dir, const fs::path& file, std::vector<std::string> args, const std::string& log) {
  std::vector<std::string> all = {"train", file.string(), "--cache-dir", (dir / "cache").string()};
  all.insert(all.end(), args.begin(), args.end());
  return mic(all, dir / log);
}

int run(const fs::path& dir, const fs::path& file, const std::string& out, std::vector<std::string> args,
        const std::string& log) {
  std::vector<std::string> all = {"run", file.string(), "--out", (dir / out).string(), "--cache-dir",
                                  (dir / "cache").string(), "--jobs", "1"};
  all.insert(all.end(), args.begin(), args.end());
  return mic(all, dir / log);
}

fs::path model_dir(const fs::path& dir, const mic::core::CellConfig& cell) {
  return mic::core::default_model_dir(cell, dir / "cache");
}

// The cell folder of `name` in a run's output.
fs::path cell_dir(const fs::path& out, const std::string& name) {
  const json manifest = mic::base::read_json(out / "experiment.json");
  for (const auto& c : manifest.at("cells"))
    if (c.at("name") == name) return out / c.at("folder").get<std::string>();
  ADD_FAILURE() << "no cell " << name << " in " << out;
  return out;
}

// The number of moves of every finished episode of a cell.
std::set<int> actions_of(const fs::path& cell) {
  std::set<int> out;
  for (const auto& r : mic::core::read_episode_log(cell / "episodes.jsonl")) {
    EXPECT_EQ(r.error, "") << r.instr_id;
    out.insert(r.actions);
  }
  return out;
}

}  // namespace

TEST(TrainingHash, LeavesOutTheEvaluationSplitAndEpisodesAndKeepsEverythingElse) {
  auto dir = mic::testing::scratch("train_hash", true);
  const std::string body = "defaults: {perceiver: test-rooms, policy: " + kTrainable + "}\n"
                           "include:\n"
                           "  - {name: base}\n"
                           "  - {name: other_split, split: train}\n"
                           "  - {name: seed1, seed: 1}\n"
                           "  - {name: trained_2, policy: {name: test-walker, params: {trainable: true, steps: 3, trained_steps: 2}}}\n"
                           "  - {name: actions_9, max_actions: 9}\n"
                           "  - {name: heldout_5, training.heldout_scans: 5}\n"
                           "  - {name: heldout_default, training.heldout_scans: 6}\n";
  const auto ex = load(write_experiment(dir, body));
  ASSERT_EQ(ex.cells.size(), 7u);
  const auto few = load(write_experiment(dir, "episodes: 4\ndefaults: {perceiver: test-rooms, policy: " + kTrainable + "}\n", "few.yaml"));
  const auto& base = ex.cells[0];
  const json config = mic::core::training_config(base);
  EXPECT_FALSE(config.contains("split")) << config.dump();
  EXPECT_FALSE(config.contains("episodes")) << config.dump();
  EXPECT_EQ(config["training"], json({{"split", "train"}, {"heldout_scans", 0}, {"validation", {"train_heldout", "val_seen"}}}));
  EXPECT_EQ(config["policy"], base.resolved["policy"]);

  // The hash is SHA-256 of the config's JSON text, as sha256sum computes it.
  write_file(dir / "config.json", config.dump());
  const auto sum = mic::testing::run_command("sha256sum " + mic::testing::shell_quote((dir / "config.json").string()));
  ASSERT_EQ(sum.status, 0) << sum.err;
  const std::string hash = mic::core::training_hash(base);
  EXPECT_EQ(sum.out.substr(0, 64), hash);
  EXPECT_EQ(mic::core::default_model_dir(base, dir / "cache"), dir / "cache" / "models" / ("test-walker-" + hash.substr(0, 16)));

  // Where a cell is evaluated does not change its model; what shapes the
  // model does (seed, policy parameters, action budget, held-out scans).
  EXPECT_EQ(mic::core::training_hash(ex.cells[1]), hash) << "split";
  EXPECT_EQ(mic::core::training_hash(few.cells.at(0)), hash) << "episodes";
  EXPECT_NE(base.hash, ex.cells[1].hash) << "the cells themselves differ";
  EXPECT_NE(base.hash, few.cells.at(0).hash);
  std::set<std::string> distinct = {hash};
  for (size_t i = 2; i < ex.cells.size(); ++i) distinct.insert(mic::core::training_hash(ex.cells[i]));
  EXPECT_EQ(distinct.size(), 6u) << "seed, trained_steps, max_actions and heldout_scans each change the model";

  // The held-out count is the config's "training" entry only, at its default
  // too: model folders keep the key they had when it was `--heldout-scans N`.
  for (const auto* cell : {&ex.cells[5], &ex.cells[6]}) {
    json expected = config;
    expected["training"]["heldout_scans"] = cell->heldout_scans;
    EXPECT_EQ(mic::core::training_config(*cell), expected) << cell->name;
  }
  EXPECT_EQ(ex.cells[6].heldout_scans, 6);
  EXPECT_FALSE(ex.cells[6].resolved.contains("training.heldout_scans")) << "the default is not in the cell's hash";
  EXPECT_EQ(ex.cells[5].resolved["training.heldout_scans"], 5) << ex.cells[5].resolved.dump();
}

TEST(MicTrain, TrainsIntoTheDefaultFolderScoresOnValSeenAndSkipsAFinishedModel) {
  auto dir = mic::testing::scratch("train_cli", true);
  const fs::path file = write_experiment(dir, "defaults: {perceiver: test-rooms, policy: " + kTrainable + "}\n"
                                              "include:\n  - {name: a}\n  - {name: a_on_train, split: train}\n"
                                              "  - {name: untrainable, policy: test-walker}\n");
  const auto ex = load(file);
  const fs::path model = model_dir(dir, ex.cells[0]);
  ASSERT_EQ(train(dir, file, {}, "train.log"), 0) << text(dir / "train.log");
  EXPECT_EQ(text(model / "steps.txt"), std::to_string(kTrainedSteps) + "\n") << "trained into the default model folder";
  const std::string log = text(dir / "train.log");
  EXPECT_NE(log.find("| a | " + model.string() + " |"), std::string::npos) << log;
  EXPECT_EQ(log.find("| a_on_train |"), std::string::npos) << "a cell differing only in its split shares the model:\n" << log;
  EXPECT_NE(log.find("skipping: cell untrainable: policy test-walker cannot be trained"), std::string::npos) << log;
  // Scored on the 12 val_seen episodes through the episode loop.
  const json metrics = mic::base::read_json(model / "val_seen_metrics.json");
  EXPECT_EQ(metrics["episodes"], 12);
  EXPECT_EQ(metrics["cell"], "a");

  // A finished model is not trained again, only scored: a hand-changed
  // model survives, and with --no-eval nothing is written at all.
  write_file(model / "steps.txt", "0\n");
  fs::remove(model / "val_seen_metrics.json");
  ASSERT_EQ(train(dir, file, {}, "again.log"), 0) << text(dir / "again.log");
  EXPECT_EQ(text(model / "steps.txt"), "0\n") << "the finished model was trained again";
  EXPECT_EQ(mic::base::read_json(model / "val_seen_metrics.json")["episodes"], 12) << "the finished model was not scored";
  fs::remove(model / "val_seen_metrics.json");
  ASSERT_EQ(train(dir, file, {"--no-eval"}, "no_eval.log"), 0) << text(dir / "no_eval.log");
  EXPECT_EQ(text(model / "steps.txt"), "0\n");
  EXPECT_FALSE(fs::exists(model / "val_seen_metrics.json"));
  EXPECT_NE(text(dir / "no_eval.log").find("| a | " + model.string() + " | 0.0 | - |"), std::string::npos)
      << text(dir / "no_eval.log");
}

TEST(MicTrain, CellAndOutErrorsNameWhatIsWrong) {
  auto dir = mic::testing::scratch("train_errors", true);
  const fs::path two = write_experiment(dir, "defaults: {perceiver: test-rooms, policy: " + kTrainable + "}\n"
                                             "include:\n  - {name: a}\n  - {name: b, seed: 1}\n");
  EXPECT_EQ(train(dir, two, {"--cell", "c"}, "cell.log"), 1);
  EXPECT_NE(text(dir / "cell.log").find(two.string() + ": no cell named 'c' (cells: a, b)"), std::string::npos)
      << text(dir / "cell.log");
  EXPECT_EQ(train(dir, two, {"--out", (dir / "m").string()}, "out.log"), 1);
  EXPECT_NE(text(dir / "out.log").find("--out names one folder but " + two.string() + " has 2 cells; pick one with --cell"),
            std::string::npos)
      << text(dir / "out.log");
  EXPECT_FALSE(fs::exists(dir / "m")) << "nothing is trained before the options are checked";
  EXPECT_FALSE(fs::exists(dir / "cache" / "models"));

  // --cell with --out trains that cell alone, into that folder.
  ASSERT_EQ(train(dir, two, {"--cell", "b", "--out", (dir / "m").string(), "--no-eval"}, "one.log"), 0)
      << text(dir / "one.log");
  EXPECT_EQ(text(dir / "m" / "steps.txt"), std::to_string(kTrainedSteps) + "\n");
  EXPECT_FALSE(fs::exists(dir / "cache" / "models")) << "no default folder was written";
  EXPECT_EQ(text(dir / "one.log").find("| a |"), std::string::npos) << text(dir / "one.log");

  // --cell naming an untrainable cell is an error; a file without any trainable cell too.
  const fs::path plain = write_experiment(dir, "defaults: {perceiver: test-rooms, policy: test-walker}\n", "plain.yaml");
  EXPECT_EQ(train(dir, plain, {"--cell", load(plain).cells.at(0).name}, "plain_cell.log"), 1);
  EXPECT_NE(text(dir / "plain_cell.log").find("cannot be trained"), std::string::npos) << text(dir / "plain_cell.log");
  EXPECT_EQ(train(dir, plain, {}, "plain.log"), 1);
  EXPECT_NE(text(dir / "plain.log").find(plain.string() + ": no cell has a trainable policy"), std::string::npos)
      << text(dir / "plain.log");
}

TEST(ModelPreparer, MicRunTrainsAMissingModelThenLoadsTheFinishedOne) {
  auto dir = mic::testing::scratch("prepare_cli", true);
  const fs::path file = write_experiment(dir, "defaults: {perceiver: test-rooms, policy: " + kTrainable + "}\n");
  const auto ex = load(file);
  const fs::path model = model_dir(dir, ex.cells[0]);
  ASSERT_EQ(run(dir, file, "out1", {}, "run1.log"), 0) << text(dir / "run1.log");
  EXPECT_EQ(text(model / "steps.txt"), std::to_string(kTrainedSteps) + "\n") << "mic run trained the missing model";
  const std::string cell = ex.cells[0].name;
  EXPECT_EQ(actions_of(cell_dir(dir / "out1", cell)), std::set<int>{kTrainedSteps}) << "the trained model acted";
  EXPECT_FALSE(fs::exists(model / "val_seen_metrics.json")) << "mic run scores the cell itself";

  // A finished model is loaded, not trained again.
  write_file(model / "steps.txt", "2\n");
  ASSERT_EQ(run(dir, file, "out2", {}, "run2.log"), 0) << text(dir / "run2.log");
  EXPECT_EQ(text(model / "steps.txt"), "2\n");
  EXPECT_EQ(actions_of(cell_dir(dir / "out2", cell)), std::set<int>{2});
}

TEST(ModelPreparer, NoTrainRefusesAnUnfinishedModelAndLoadsAFinishedOne) {
  auto dir = mic::testing::scratch("no_train_cli", true);
  const fs::path file = write_experiment(dir, "defaults: {perceiver: test-rooms, policy: " + kTrainable + "}\n");
  const auto ex = load(file);
  const fs::path model = model_dir(dir, ex.cells[0]);
  const std::string cell = ex.cells[0].name;
  EXPECT_EQ(run(dir, file, "out1", {"--no-train"}, "run1.log"), 1) << text(dir / "run1.log");
  const std::string log = text(dir / "run1.log");
  EXPECT_NE(log.find("the model of cell " + cell + " is not trained (" + model.string() + ")"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(model / "steps.txt")) << "--no-train trained";
  EXPECT_TRUE(mic::core::read_episode_log(cell_dir(dir / "out1", cell) / "episodes.jsonl").empty())
      << "an untrained model's episodes became results";

  // The defect this guards: a model `mic train` finished must be used.
  ASSERT_EQ(train(dir, file, {"--no-eval"}, "train.log"), 0) << text(dir / "train.log");
  ASSERT_EQ(run(dir, file, "out2", {"--no-train"}, "run2.log"), 0) << text(dir / "run2.log");
  EXPECT_EQ(actions_of(cell_dir(dir / "out2", cell)), std::set<int>{kTrainedSteps});
}

TEST(ModelPreparer, AModelTrainedByOtherCodeIsSaidAndUsedOnlyWithReuseStale) {
  auto dir = mic::testing::scratch("stale_model_cli", true);
  const fs::path file = write_experiment(dir, "defaults: {perceiver: test-rooms, policy: " + kTrainable + "}\n");
  const auto ex = load(file);
  const std::string cell = ex.cells[0].name;
  // A finished model of this cell's training config, but trained by another build of the policy.
  json old = mic::core::training_config(ex.cells[0]);
  old["policy"]["code"]["library"] = std::string(64, 'a');
  const fs::path stale = dir / "cache" / "models" / "test-walker-00000000000000aa";
  fs::create_directories(stale);
  write_file(stale / "config.json", json{{"config", old}}.dump());
  write_file(stale / "steps.txt", "2\n");
  EXPECT_EQ(run(dir, file, "out1", {"--no-train"}, "run1.log"), 1) << text(dir / "run1.log");
  const std::string log = text(dir / "run1.log");
  EXPECT_NE(log.find("model folder " + stale.string() + " was trained by other code (policy test-walker's library "
                     "changed (sha256 aaaaaaaa.. -> "),
            std::string::npos) << log;
  ASSERT_EQ(run(dir, file, "out2", {"--no-train", "--reuse-stale"}, "run2.log"), 0) << text(dir / "run2.log");
  EXPECT_NE(text(dir / "run2.log").find("--reuse-stale: its model is " + stale.string()), std::string::npos);
  EXPECT_EQ(actions_of(cell_dir(dir / "out2", cell)), std::set<int>{2}) << "the stale model acted";
}

// The held-out scan count shapes the model, so it keys the cell too: a cell
// finished with one count is not tabled as the result of another (it was,
// when the count was `mic run --heldout-scans N`).
TEST(ModelPreparer, AnotherHeldoutCountIsAnotherCell) {
  auto dir = mic::testing::scratch("heldout_cell", true);
  const fs::path file = write_experiment(dir, "defaults: {perceiver: test-rooms, policy: " + kTrainable + "}\n");
  ASSERT_EQ(run(dir, file, "out", {}, "first.log"), 0) << text(dir / "first.log");
  // A new cell, whose model is trained anew: 1 held-out scan of the fixture's 1 leaves nothing to train on.
  EXPECT_EQ(run(dir, file, "out", {"training.heldout_scans=1"}, "again.log"), 1) << text(dir / "again.log");
  EXPECT_NE(text(dir / "again.log").find("heldout_scans: 1 held-out scans of 1 train scans leaves nothing to train on"),
            std::string::npos) << text(dir / "again.log");
  EXPECT_NE(text(dir / "again.log").find("fixture: 1 cell(s), 12 episode(s) to run"), std::string::npos)
      << "the finished cell of 0 held-out scans was taken for it:\n" << text(dir / "again.log");
}

// The old flag is a bad command line (exit 2) saying what to write instead.
TEST(MicTrain, TheHeldoutScansFlagIsRefusedNamingTheAxis) {
  auto dir = mic::testing::scratch("heldout_flag", true);
  const fs::path file = write_experiment(dir, "defaults: {perceiver: test-rooms, policy: " + kTrainable + "}\n");
  EXPECT_EQ(train(dir, file, {"--heldout-scans", "3"}, "train.log"), 2);
  EXPECT_NE(text(dir / "train.log").find("mic train: --heldout-scans is gone: the held-out scan count is the experiment "
                                         "key training.heldout_scans (default 6), part of the cell's hash; write `mic "
                                         "train FILE training.heldout_scans=N`, or `training: {heldout_scans: N}` in the file"),
            std::string::npos) << text(dir / "train.log");
  EXPECT_EQ(run(dir, file, "out", {"--heldout-scans=3"}, "run.log"), 2);
  EXPECT_NE(text(dir / "run.log").find("mic run: --heldout-scans is gone"), std::string::npos) << text(dir / "run.log");
  EXPECT_EQ(run(dir, file, "out", {"--heldout", "3"}, "prefix.log"), 2) << "a prefix Program_options would take";
  EXPECT_FALSE(fs::exists(dir / "out")) << "nothing runs";
  EXPECT_FALSE(fs::exists(dir / "cache" / "models"));
}

namespace {
// Two shards of one run (same cache) need the same model at once: one trains
// it, the other waits for the folder's lock, then loads the finished model
// (before the lock both trained into one folder; issue 31, 2).
TEST(ModelPreparer, TwoShardsNeedingOneModelTrainItOnce) {
  auto dir = mic::testing::scratch("train_lock", true);
  const fs::path train_log = dir / "trainings.txt";
  const fs::path file = write_experiment(
      dir, "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {trainable: true, steps: 3, "
           "trained_steps: 1, train_ms: 1500, train_log: " + train_log.string() + "}}}\n");
  std::vector<pid_t> shards;
  for (const std::string k : {"1", "2"}) {
    shards.push_back(mic::testing::spawn({"run", file.string(), "--out", (dir / ("out" + k)).string(), "--cache-dir",
                                          (dir / "cache").string(), "--jobs", "1",
                                          "--shard", k + "/2"},
                                         dir / ("shard" + k + ".log")));
  }
  for (size_t i = 0; i < shards.size(); ++i)
    EXPECT_EQ(mic::testing::wait_for(shards[i]), 0) << text(dir / ("shard" + std::to_string(i + 1) + ".log"));
  const std::string trainings = text(train_log);
  EXPECT_EQ(std::count(trainings.begin(), trainings.end(), '\n'), 2) << "trained more than once:\n" << trainings;
  EXPECT_NE((text(dir / "shard1.log") + text(dir / "shard2.log")).find("is in use by mic training cell"),
            std::string::npos)
      << "the second shard did not say whom it waits for";
}
}  // namespace
