// LM token accounting end to end (issue 16): the fixture LM planner asks the
// counting LM (tokens = words, priced per 1,000 tokens); every episode record,
// cell summary, the table and the run's printed summary carry the counts,
// split into model calls and cache answers; a re-run answered by the cache
// counts the same tokens and costs nothing.
#include <gtest/gtest.h>

#include <cstdio>
#include <sstream>

#include "lm/lm_usage.hpp"
#include "runner/report.hpp"
#include "runner/runner.hpp"
#include "runner_test_support.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using mic::core::LmUsage;

std::int64_t words(const std::string& s) {
  std::istringstream in(s);
  std::int64_t n = 0;
  for (std::string w; in >> w;) ++n;
  return n;
}

mic::core::RunResult run(const fs::path& dir, const std::string& out, std::ostringstream& log, bool with_lm = true) {
  const fs::path file = dir / "exp.yaml";
  mic::testing::write_file(
      file, mic::testing::fixture_header(dir) +
                (with_lm ? "defaults: {perceiver: test-rooms, policy: test-walker, planner: [hli, test-lm-planner], lm: "
                           "{name: test-counting, params: {count_file: " + (dir / "lm_calls.txt").string() +
                           ", price_per_1k_tokens: 2.0}}}\n"
                         : std::string("defaults: {perceiver: test-rooms, policy: test-walker, planner: [hli]}\n")) +
                "matrix: {seed: [0, 1]}\n");
  mic::core::PluginRegistry registry;
  return mic::core::run_experiment(mic::testing::fixture_run_options(dir, file, out, 1, log), registry);
}

// Checks every record of a cell against its prompts; returns the cell's sum.
LmUsage check_cell(const fs::path& cell_dir) {
  LmUsage sum;
  for (const auto& r : mic::core::read_episode_log(cell_dir / "episodes.jsonl")) {
    const LmUsage u = LmUsage::of_record(r);
    std::uint64_t prompt_tokens = 0, completion_tokens = 0;
    for (const auto& p : r.at("prompts")) {
      EXPECT_EQ(p.at("prompt_tokens").get<std::int64_t>(), words(p.at("prompt").get<std::string>())) << p.dump();
      EXPECT_EQ(p.at("completion_tokens").get<std::int64_t>(), words(p.at("completion").get<std::string>()));
      EXPECT_EQ(p.at("cost").get<double>() >= 0, !p.at("cached").get<bool>()) << "only model answers cost";
      prompt_tokens += p.at("prompt_tokens").get<std::uint64_t>();
      completion_tokens += p.at("completion_tokens").get<std::uint64_t>();
    }
    EXPECT_EQ(u.model.answers + u.cache.answers, r.at("prompts").size()) << r.at("instr_id");
    EXPECT_EQ(u.model.prompt_tokens + u.cache.prompt_tokens, prompt_tokens);
    EXPECT_EQ(u.model.completion_tokens + u.cache.completion_tokens, completion_tokens);
    EXPECT_NEAR(u.model.cost, 2.0 * static_cast<double>(u.model.tokens()) / 1000, 1e-12);
    sum += u;
  }
  const json summary = mic::base::read_json(cell_dir / "summary.json");
  EXPECT_EQ(summary.at("lm"), sum.to_json()) << "the cell's totals are its episodes' sums";
  return sum;
}

std::string dollars(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "$%.4f", v);
  return b;
}

}  // namespace

TEST(LmAccounting, EpisodesCellsAndTheRunCountTokensSplitIntoModelCallsAndCacheAnswers) {
  auto dir = mic::testing::scratch("lm_accounting");
  std::ostringstream log;
  auto first = run(dir, "out", log);
  ASSERT_EQ(first.exit_code(), 0) << log.str();
  ASSERT_EQ(first.cells.size(), 2u);
  LmUsage total;
  for (const auto& c : first.cells) {
    const LmUsage cell = check_cell(c.dir);
    EXPECT_EQ(cell.to_json(), c.lm.to_json()) << "every episode ran in this run";
    total += cell;
  }
  EXPECT_EQ(first.lm_usage.to_json(), total.to_json());
  EXPECT_EQ(first.lm_usage.model.answers, mic::testing::lm_calls(dir)) << "one model answer per prompt the LM saw";
  EXPECT_GT(first.lm_usage.cache.answers, 0u) << "seed 1 asks seed 0's prompts";
  EXPECT_GT(first.lm_usage.model.prompt_tokens, 0u);
  const std::string text = log.str();
  EXPECT_NE(text.find("LM model calls: " + mic::core::thousands(first.lm_usage.model.answers) + " answer(s) in "),
            std::string::npos)
      << text;
  EXPECT_NE(text.find(" prompt + " + mic::core::thousands(first.lm_usage.model.completion_tokens) + " completion tokens"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("LM cache answers: " + mic::core::thousands(first.lm_usage.cache.answers) + " answer(s)"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("LM estimated cost: " + dollars(first.lm_usage.model.cost) + " for " +
                      mic::core::thousands(first.lm_usage.model.answers) + " priced answer(s)\n"),
            std::string::npos)
      << text;
  EXPECT_NEAR(first.lm_usage.model.cost, 2.0 * static_cast<double>(first.lm_usage.model.tokens()) / 1000, 1e-9);

  // The table carries each cell's answers and tokens, model's and cache's together.
  const std::string csv = mic::base::read_text(dir / "out" / "table.csv");
  const LmUsage cell0 = LmUsage::of_record(mic::base::read_json(first.cells[0].dir / "summary.json"));
  EXPECT_NE(csv.find("," + std::to_string(cell0.model.answers + cell0.cache.answers) + "," +
                     std::to_string(cell0.model.prompt_tokens + cell0.cache.prompt_tokens) + "," +
                     std::to_string(cell0.model.completion_tokens + cell0.cache.completion_tokens) +
                     ","),  // then the intervals' columns
            std::string::npos)
      << csv;

  // A new output folder: every answer from the cache, the same tokens, no cost.
  std::ostringstream again_log;
  auto again = run(dir, "out2", again_log);
  ASSERT_EQ(again.exit_code(), 0) << again_log.str();
  EXPECT_EQ(again.lm_usage.model.answers, 0u);
  EXPECT_EQ(again.lm_usage.cache.answers, total.model.answers + total.cache.answers);
  EXPECT_EQ(again.lm_usage.cache.prompt_tokens, total.model.prompt_tokens + total.cache.prompt_tokens);
  EXPECT_EQ(again.lm_usage.cache.completion_tokens, total.model.completion_tokens + total.cache.completion_tokens);
  for (const auto& c : again.cells) check_cell(c.dir);
  EXPECT_EQ(again_log.str().find("LM estimated cost"), std::string::npos) << again_log.str();
  EXPECT_NE(again_log.str().find("LM model calls: 0 answer(s) in 0 call(s)"), std::string::npos) << again_log.str();
  EXPECT_EQ(mic::base::read_text(dir / "out2" / "table.csv"), csv) << "the table does not depend on the cache";
}

TEST(LmAccounting, TheReportShowsEachCellsUsageAndTheTotalOnlyWhenAnLmWasUsed) {
  auto dir = mic::testing::scratch("lm_report");
  std::ostringstream log;
  auto r = run(dir, "out", log);
  ASSERT_EQ(r.exit_code(), 0) << log.str();
  const std::string html = mic::core::render_report(dir / "out");
  EXPECT_NE(html.find("<h2>LM usage</h2>"), std::string::npos) << html;
  for (const auto& c : r.cells) {
    const LmUsage u = LmUsage::of_record(mic::base::read_json(c.dir / "summary.json"));
    EXPECT_NE(html.find("<td>" + c.name + "</td><td>" + mic::core::thousands(u.model.answers) + "</td><td>" +
                        mic::core::thousands(u.model.prompt_tokens) + " + " +
                        mic::core::thousands(u.model.completion_tokens) + "</td>"),
              std::string::npos)
        << c.name << "\n" << html;
  }
  EXPECT_NE(html.find("<td>all cells</td><td>" + mic::core::thousands(r.lm_usage.model.answers) + "</td>"),
            std::string::npos)
      << html;
  EXPECT_NE(html.find("<td>" + dollars(r.lm_usage.model.cost) + "</td></tr>"), std::string::npos) << html;

  std::ostringstream plain_log;
  ASSERT_EQ(run(dir, "no_lm", plain_log, false).exit_code(), 0) << plain_log.str();
  EXPECT_EQ(mic::core::render_report(dir / "no_lm").find("LM usage"), std::string::npos);
  EXPECT_EQ(plain_log.str().find("LM model calls"), std::string::npos) << plain_log.str();
}
