// The runner in-process on the fixture world: jobs do not change results,
// failing plugins are reported per episode, the oracle is wired, a re-run
// makes no LM call, a cell without an LM fails with a message naming it.
#include <gtest/gtest.h>

#include <regex>

#include "runner/runner.hpp"
#include "runner/table.hpp"
#include "runner_test_support.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

mic::core::RunResult run(const fs::path& dir, const std::string& body, const std::string& out, int jobs,
                         mic::testing::PreparePolicy prepare = {}) {
  const fs::path file = dir / "exp.yaml";
  mic::testing::write_file(file, mic::testing::fixture_header(dir) + body);
  std::ostringstream log;
  mic::core::PluginRegistry registry;
  return mic::core::run_experiment(mic::testing::fixture_run_options(dir, file, out, jobs, log, std::move(prepare)),
                                   registry);
}

const std::string kMatrix =
    "matrix:\n"
    "  planner: [[hli], [hli, test-lm-planner]]\n"
    "  seed: [0, 1]\n";

TEST(Runner, JobsDoNotChangeResults) {
  auto dir = mic::testing::scratch("jobs");
  const std::string exp = kMatrix + "defaults: {perceiver: test-rooms, policy: test-walker, lm: " +
                          mic::testing::counting_lm(dir) + "}\n";
  auto one = run(dir, exp, "jobs1", 1);
  ASSERT_EQ(one.exit_code(), 0);
  auto two = run(dir, exp, "jobs2", 2);
  ASSERT_EQ(two.exit_code(), 0);
  ASSERT_EQ(one.cells.size(), 4u);
  EXPECT_EQ(mic::testing::run_content(dir / "jobs1"), mic::testing::run_content(dir / "jobs2"));
  // The submission is in the split's order whatever order episodes finished in.
  const json sub = mic::base::read_json(one.cells[2].dir / "submission.json");
  ASSERT_EQ(sub.size(), 12u);
  EXPECT_EQ(sub[0]["instr_id"], "100_13_0");
  EXPECT_EQ(sub[11]["instr_id"], "105_16_1");
  // The LM planner wrote W_G and W_S and its prompts were recorded.
  const auto records = mic::core::read_episode_log(one.cells[2].dir / "episodes.jsonl");
  EXPECT_EQ(records[0].w.goal.object.rfind("answer ", 0), 0u) << records[0].w.goal.object;
  EXPECT_FALSE(records[0].w.steps.empty());
  EXPECT_FALSE(records[0].prompts.empty());
  EXPECT_FALSE(records[0].steps.empty());
  // Seed groups: a mean +- std row per planner.
  const auto table = mic::core::read_matrix_table(dir / "jobs1");
  ASSERT_EQ(table.rows.size(), 6u);
  EXPECT_TRUE(table.rows[2].aggregate);
  EXPECT_EQ(table.rows[2].cell, "hli");
  EXPECT_EQ(table.rows[2].seeds, 2u);
  EXPECT_NE(one.table.find("| **hli** (mean ± std, 2 seeds)"), std::string::npos) << one.table;
}

// --lm-batch coalesces concurrent episodes' prompts (issue 15): the same
// results as one prompt at a time, from fewer model calls. The batched run
// has an LM cache of its own, so that it cannot answer from the first run's.
TEST(Runner, CoalescedPromptsDoNotChangeResults) {
  auto dir = mic::testing::scratch("lm_batch");
  const std::string exp = kMatrix + "defaults: {perceiver: test-rooms, policy: test-walker, lm: " +
                          mic::testing::counting_lm(dir) + "}\n";
  auto single = run(dir, exp, "single", 2);
  ASSERT_EQ(single.exit_code(), 0);
  const size_t single_calls = mic::testing::lm_calls(dir);
  ASSERT_GT(single_calls, 0u);

  std::ostringstream log;
  auto options = mic::testing::fixture_run_options(dir, dir / "exp.yaml", "batched", 2, log);
  options.lm_batching = {4, 50.0};
  options.lm_cache = dir / "batched_lm_cache.sqlite";
  mic::core::PluginRegistry registry;
  auto batched = mic::core::run_experiment(options, registry);
  ASSERT_EQ(batched.exit_code(), 0) << log.str();

  EXPECT_EQ(mic::testing::run_content(dir / "single"), mic::testing::run_content(dir / "batched"));
  EXPECT_EQ(mic::testing::lm_calls(dir) - single_calls, single_calls) << "the same prompts were answered, once each";
  std::smatch m;
  const std::string text = log.str();
  ASSERT_TRUE(std::regex_search(text, m, std::regex("LM batching: (\\d+) prompt\\(s\\) in (\\d+) model call\\(s\\)"))) << text;
  EXPECT_EQ(std::stoul(m[1]), single_calls);
  EXPECT_LT(std::stoul(m[2]), std::stoul(m[1])) << "some model calls carried several episodes' prompts\n" << text;
}

TEST(Runner, FailingPolicyIsReportedPerEpisodeAndCounted) {
  auto dir = mic::testing::scratch("failing");
  auto r = run(dir,
               "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {fail_on: 100_13_0, "
               "invalid_on: 102_12_0 102_12_1}}}\n",
               "out", 2);
  ASSERT_EQ(r.cells.size(), 1u);
  EXPECT_EQ(r.cells[0].failed, 3u);  // 100_13_0, 102_12_0, 102_12_1
  EXPECT_TRUE(r.cells[0].finished);
  const json summary = mic::base::read_json(r.cells[0].dir / "summary.json");
  EXPECT_EQ(summary["episodes"], 12);
  EXPECT_EQ(summary["failed_episodes"], 3);
  const json sub = mic::base::read_json(r.cells[0].dir / "submission.json");
  EXPECT_EQ(sub.size(), 12u) << "failed episodes are submitted, never dropped";
  for (const auto& rec : mic::core::read_episode_log(r.cells[0].dir / "episodes.jsonl")) {
    const std::string& id = rec.instr_id;
    const std::string& error = rec.error;
    if (id == "100_13_0") {
      EXPECT_NE(error.find("policy test-walker(fail_on=100_13_0,invalid_on=102_12_0 102_12_1): act threw: test-walker: told to fail"),
                std::string::npos) << error;
    } else if (id.rfind("102_", 0) == 0) {
      EXPECT_NE(error.find("invalid action from policy"), std::string::npos) << error;
      EXPECT_NE(error.find("no-such-viewpoint"), std::string::npos) << error;
      EXPECT_EQ(rec.end_reason, "error");
    } else {
      EXPECT_EQ(error, "") << id;
    }
  }
}

TEST(Runner, OracleCellIsWiredAndMarked) {
  auto dir = mic::testing::scratch("oracle");
  auto r = run(dir,
               "defaults: {perceiver: test-rooms, policy: test-walker}\n"
               "include: [{name: walker}, {name: oracle, policy: oracle}]\n",
               "out", 2);
  ASSERT_EQ(r.exit_code(), 0);
  const json m = mic::base::read_json(r.cells[1].dir / "metrics.json");
  EXPECT_DOUBLE_EQ(m["SR"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(m["RGS"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(m["SPL"].get<double>(), 100.0);
  EXPECT_NE(r.table.find("| oracle (oracle) |"), std::string::npos) << r.table;
  EXPECT_NE(r.table.find("| walker |"), std::string::npos) << r.table;
}

TEST(Runner, RerunMakesNoLmCallAndRecomputesNothing) {
  auto dir = mic::testing::scratch("rerun");
  const std::string body = "defaults: {perceiver: test-rooms, policy: test-walker, planner: [hli, test-lm-planner], lm: " +
                           mic::testing::counting_lm(dir) + "}\nmatrix: {seed: [0, 1]}\n";
  auto first = run(dir, body, "out", 2);
  ASSERT_EQ(first.exit_code(), 0);
  const size_t calls = mic::testing::lm_calls(dir);
  EXPECT_GT(calls, 12u);
  // Seeds share prompts: the second cell is answered from the cache.
  EXPECT_GT(first.lm.hits, 0u);
  EXPECT_EQ(first.lm.inner_requests, calls);
  // The same output: nothing runs. A new output: every prompt comes from the cache.
  auto again = run(dir, body, "out", 2);
  EXPECT_EQ(again.cells[0].ran + again.cells[1].ran, 0u);
  auto fresh = run(dir, body, "out2", 1);
  EXPECT_EQ(fresh.cells[0].ran, 12u);
  EXPECT_EQ(mic::testing::lm_calls(dir), calls) << "a re-run made LM calls";
  EXPECT_EQ(fresh.lm.inner_requests, 0u);
  EXPECT_EQ(mic::testing::run_content(dir / "out"), mic::testing::run_content(dir / "out2"));
}

TEST(Runner, AReusedCellIsTabledUnderTheNameTheFileGivesItNow) {
  auto dir = mic::testing::scratch("relabel");
  const std::string defaults = "defaults: {perceiver: test-rooms, policy: test-walker}\n";
  // Alone, the seeds' cells are "seed0"/"seed1"; beside steps: 4 they are
  // "steps=3_seed0"/"steps=3_seed1" (3 is the default): the same hashes, so
  // the second run reuses them.
  ASSERT_EQ(run(dir, defaults + "matrix: {seed: [0, 1]}\n", "out", 1).exit_code(), 0);
  auto wider = run(dir, defaults + "matrix: {policy.params.steps: [3, 4], seed: [0, 1]}\n", "out", 1);
  ASSERT_EQ(wider.exit_code(), 0);
  ASSERT_EQ(wider.cells.size(), 4u);
  EXPECT_EQ(wider.cells[0].ran, 0u) << "the finished cell is reused";
  const auto table = mic::core::read_matrix_table(dir / "out");
  ASSERT_EQ(table.rows.size(), 6u);
  EXPECT_EQ(table.rows[0].cell, "steps=3_seed0");
  EXPECT_EQ(table.rows[1].cell, "steps=3_seed1");
  EXPECT_EQ(table.rows[2].cell, "steps=3") << "the mean row's label is the group's";
}

TEST(Runner, CellWithoutLmFailsNamingTheCellAndOthersRun) {
  auto dir = mic::testing::scratch("nolm");
  auto r = run(dir,
               "defaults: {perceiver: test-rooms, policy: test-walker}\n"
               "matrix: {planner: [[hli], [hli, test-lm-planner]]}\n",
               "out", 2);
  ASSERT_EQ(r.cells.size(), 2u);
  EXPECT_TRUE(r.cells[0].finished);
  EXPECT_FALSE(r.cells[1].finished);
  EXPECT_NE(r.cells[1].error.find("cell 'hli+test-lm-planner'"), std::string::npos) << r.cells[1].error;
  EXPECT_NE(r.cells[1].error.find("set `lm:`"), std::string::npos) << r.cells[1].error;
  EXPECT_EQ(r.exit_code(), 1);
  EXPECT_NE(r.table.find("Not finished"), std::string::npos) << r.table;
}

TEST(Runner, EpisodeSubsetIsScoredOnItself) {
  auto dir = mic::testing::scratch("subset");
  auto r = run(dir, "episodes: 5\ndefaults: {perceiver: test-rooms, policy: oracle}\n", "out", 1);
  ASSERT_EQ(r.exit_code(), 0);
  const json summary = mic::base::read_json(r.cells[0].dir / "summary.json");
  EXPECT_EQ(summary["episodes"], 5);
  EXPECT_DOUBLE_EQ(summary["metrics"]["SR"].get<double>(), 100.0);
  const json sub = mic::base::read_json(r.cells[0].dir / "submission.json");
  EXPECT_EQ(sub[1]["instr_id"], "101_17_0");  // 12 episodes, 5 evenly spaced: 0, 2, 4, 7, 9
}

TEST(Runner, TornLastLineIsDroppedOnResume) {
  auto dir = mic::testing::scratch("torn");
  const std::string body = "defaults: {perceiver: test-rooms, policy: test-walker}\n";
  auto first = run(dir, body, "out", 1);
  ASSERT_EQ(first.exit_code(), 0);
  const fs::path log = first.cells[0].dir / "episodes.jsonl";
  const std::string text = mic::base::read_text(log);
  // Keep 4 lines and half of the 5th, as a kill mid-write would; drop the results.
  size_t cut = 0;
  for (int i = 0; i < 4; ++i) cut = text.find('\n', cut) + 1;
  mic::testing::write_file(log, text.substr(0, cut + 20));
  for (const char* f : {"submission.json", "metrics.json", "summary.json"}) fs::remove(first.cells[0].dir / f);
  auto resumed = run(dir, body, "out", 2);
  EXPECT_EQ(resumed.cells[0].reused, 4u);
  EXPECT_EQ(resumed.cells[0].ran, 8u);
  EXPECT_EQ(mic::core::read_episode_log(log).size(), 12u);
}

}  // namespace

TEST(Runner, ATrainablePolicyGetsThePreparedModelDirOrItsCellFails) {
  auto dir = mic::testing::scratch("prepare");
  fs::create_directories(dir / "model");
  mic::testing::write_file(dir / "model" / "steps.txt", "0\n");
  std::vector<std::string> asked;
  auto prepare = [&](const mic::core::CellConfig& cell, const mic::core::DataPaths&,
                     mic::core::LanguageModelPool&) -> fs::path {
    asked.push_back(cell.name);
    if (cell.name == "broken") throw std::runtime_error("no training data");
    return dir / "model";
  };
  const std::string exp = "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {trainable: true}}}\n"
                          "include:\n"
                          "  - {name: prepared}\n"
                          "  - {name: broken, seed: 1}\n"
                          "  - {name: untrainable, policy: test-walker}\n";
  auto r = run(dir, exp, "out", 1, prepare);
  EXPECT_EQ(asked, (std::vector<std::string>{"prepared", "broken"}))
      << "only a cell whose policy, as configured, has kTrainable asks (capability_when trainable=true)";
  ASSERT_EQ(r.cells.size(), 3u);
  EXPECT_TRUE(r.cells[0].finished);
  for (const auto& rec : mic::core::read_episode_log(r.cells[0].dir / "episodes.jsonl"))
    EXPECT_EQ(rec.actions, 0) << "the prepared model (0 steps) acted, not the configured 3";
  EXPECT_FALSE(r.cells[1].finished);
  EXPECT_NE(r.cells[1].error.find("preparing its policy's model failed: no training data"), std::string::npos)
      << r.cells[1].error;
  EXPECT_TRUE(r.cells[2].finished);
  EXPECT_EQ(r.exit_code(), 1);

  // Without a hook, a trainable cell is refused rather than run untrained.
  auto r2 = run(dir, "defaults: {perceiver: test-rooms, policy: {name: test-walker, params: {trainable: true}}}\n",
                "out2", 1);
  ASSERT_EQ(r2.cells.size(), 1u);
  EXPECT_FALSE(r2.cells[0].finished);
  EXPECT_NE(r2.cells[0].error.find("is trainable, but this run has no way to find its model"), std::string::npos)
      << r2.cells[0].error;
}
