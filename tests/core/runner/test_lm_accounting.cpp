// LM token accounting end to end (issue 16): the fixture LM planner asks the
// counting LM (tokens = words, priced per 1,000 tokens); every episode record,
// cell summary, the table and the run's printed summary carry the counts,
// split into model calls and cache answers; a re-run answered by the cache
// counts the same tokens and costs nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <vector>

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
  for (const auto& record : mic::core::read_episode_log(cell_dir / "episodes.jsonl")) {
    const nlohmann::json r = record.to_json();  // the fields as the log writes them
    const LmUsage u = LmUsage::of_record(r);
    std::uint64_t prompt_tokens = 0, completion_tokens = 0;
    for (const auto& p : r.at("prompts")) {
      EXPECT_EQ(p.at("prompt_tokens").get<std::int64_t>(), words(p.at("prompt").get<std::string>())) << p.dump();
      EXPECT_EQ(p.at("completion_tokens").get<std::int64_t>(), words(p.at("completion").get<std::string>()));
      if (p.at("cached").get<bool>()) EXPECT_EQ(p.at("cost").get<double>(), 0.0) << "cache answers cost 0";
      else EXPECT_GT(p.at("cost").get<double>(), 0.0) << "model answers are priced";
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

std::string fixed6(double v) {
  char b[48];
  std::snprintf(b, sizeof b, "%.6f", v);
  return b;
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
  EXPECT_NE(text.find("LM model calls: " + mic::core::thousands(first.lm_usage.model.calls) + " call(s) answered " +
                      mic::core::thousands(first.lm_usage.model.answers) + " prompt(s), "),
            std::string::npos)
      << text;
  EXPECT_NE(text.find(" prompt + " + mic::core::thousands(first.lm_usage.model.completion_tokens) + " completion tokens paid"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("LM cache answers: " + mic::core::thousands(first.lm_usage.cache.answers) + " prompt(s)"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("LM cost: " + dollars(first.lm_usage.model.cost) + " paid for " +
                      mic::core::thousands(first.lm_usage.model.answers) + " priced model answer(s); "),
            std::string::npos)
      << text;
  EXPECT_NEAR(first.lm_usage.model.cost, 2.0 * static_cast<double>(first.lm_usage.model.tokens()) / 1000, 1e-9);

  // The table carries each cell's answers and tokens, model's and cache's together.
  const std::string csv = mic::base::read_text(dir / "out" / "table.csv");
  const LmUsage cell0 = LmUsage::of_record(mic::base::read_json(first.cells[0].dir / "summary.json"));
  EXPECT_NE(csv.find("," + std::to_string(cell0.model.answers + cell0.cache.answers) + "," +
                     std::to_string(cell0.model.prompt_tokens + cell0.cache.prompt_tokens) + "," +
                     std::to_string(cell0.model.completion_tokens + cell0.cache.completion_tokens) + "," +
                     fixed6(cell0.computed().cost) + ","),  // then the intervals' columns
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
  EXPECT_NE(again_log.str().find("LM cost: $0.0000 paid for 0 priced model answer(s); " + dollars(total.computed().cost)),
            std::string::npos)
      << again_log.str();
  EXPECT_NE(again_log.str().find("LM model calls: 0 call(s) answered 0 prompt(s)"), std::string::npos) << again_log.str();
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
    EXPECT_NE(html.find("<td>" + c.name + "</td><td>" + mic::core::thousands(u.model.calls) + "</td><td>" +
                        mic::core::thousands(u.model.answers) + "</td><td>" +
                        mic::core::thousands(u.model.prompt_tokens) + " + " +
                        mic::core::thousands(u.model.completion_tokens) + "</td>"),
              std::string::npos)
        << c.name << "\n" << html;
  }
  EXPECT_NE(html.find("<td>all cells</td><td>" + mic::core::thousands(r.lm_usage.model.calls) + "</td><td>" +
                      mic::core::thousands(r.lm_usage.model.answers) + "</td>"),
            std::string::npos)
      << html;
  EXPECT_NE(html.find("<td>" + dollars(r.lm_usage.model.cost) + "</td><td>" + dollars(r.lm_usage.computed().cost) +
                      "</td></tr>"),
            std::string::npos)
      << html;

  std::ostringstream plain_log;
  ASSERT_EQ(run(dir, "no_lm", plain_log, false).exit_code(), 0) << plain_log.str();
  EXPECT_EQ(mic::core::render_report(dir / "no_lm").find("LM usage"), std::string::npos);
  EXPECT_EQ(plain_log.str().find("LM model calls"), std::string::npos) << plain_log.str();
}

// Issue 29 item 6: one definition of the LM counts, the same in the run's
// closing lines, table.csv, the report and the episode records; a prompt
// record no model answered (the planner's retrieved demonstration) is none
// of them, and cache answers cost 0.
TEST(LmAccounting, TheClosingLinesTheTableTheReportAndTheRecordsAgree) {
  auto dir = mic::testing::scratch("lm_agree");
  const fs::path file = dir / "exp.yaml";
  mic::testing::write_file(
      file, mic::testing::fixture_header(dir) +
                "defaults: {perceiver: test-rooms, policy: test-walker, planner: [hli, {name: test-lm-planner, params: "
                "{demo: true}}], lm: {name: test-counting, params: {count_file: " + (dir / "lm_calls.txt").string() +
                ", price_per_1k_tokens: 2.0}}}\nmatrix: {seed: [0, 1]}\n");
  std::ostringstream log;
  mic::core::PluginRegistry registry;
  const auto r = mic::core::run_experiment(mic::testing::fixture_run_options(dir, file, "out", 1, log), registry);
  ASSERT_EQ(r.exit_code(), 0) << log.str();
  const LmUsage& u = r.lm_usage;
  ASSERT_GT(u.model.answers, 0u);
  ASSERT_GT(u.cache.answers, 0u);

  // The records: every prompt labelled; the demonstrations by no model.
  std::uint64_t model = 0, cache = 0, none = 0, episodes = 0;
  for (const auto& c : r.cells) {
    for (const auto& record : mic::core::read_episode_log(c.dir / "episodes.jsonl")) {
      ++episodes;
      const nlohmann::json written = record.to_json();  // the fields as the log writes them
      for (const auto& p : written.at("prompts")) {
        const std::string by = p.at("answered_by").get<std::string>();
        (by == "model" ? model : by == "cache" ? cache : none) += 1;
        if (by != "model") EXPECT_EQ(p.at("cost").get<double>(), 0.0) << p.dump();
        EXPECT_EQ(p.at("cached").get<bool>(), by == "cache") << p.dump();
        EXPECT_EQ(by == "none", p.at("source") == "test/demo") << p.dump();
      }
    }
  }
  EXPECT_EQ(model, u.model.answers);
  EXPECT_EQ(cache, u.cache.answers);
  EXPECT_EQ(none, episodes) << "one demonstration per episode, never counted as an LM answer";
  EXPECT_EQ(u.model.answers, mic::testing::lm_calls(dir));

  // The closing lines.
  const std::string text = log.str();
  EXPECT_NE(text.find("LM model calls: " + mic::core::thousands(u.model.calls) + " call(s) answered " +
                      mic::core::thousands(u.model.answers) + " prompt(s), " + mic::core::thousands(u.model.prompt_tokens) +
                      " prompt + " + mic::core::thousands(u.model.completion_tokens) + " completion tokens paid"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("LM cache answers: " + mic::core::thousands(u.cache.answers) + " prompt(s)"), std::string::npos) << text;
  EXPECT_NE(text.find(dollars(u.computed().cost) + " as computed"), std::string::npos) << text;
  EXPECT_EQ(text.find("more prompt(s) went to models"), std::string::npos) << text;

  // table.csv: its answers, tokens and cost per cell sum to the run's.
  std::istringstream csv(mic::base::read_text(dir / "out" / "table.csv"));
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> header;
  std::string name;
  for (std::istringstream h(line); std::getline(h, name, ',');) header.push_back(name);
  // Counted from the end: a quoted cell name may hold commas.
  const auto from_end = [&header](const std::string& name) {
    return header.end() - std::find(header.begin(), header.end(), name);
  };
  std::uint64_t answers = 0, prompt_tokens = 0;
  double cost = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::string field;
    for (std::istringstream l(line); std::getline(l, field, ',');) f.push_back(field);
    if (!line.empty() && line.back() == ',') f.push_back("");  // getline drops a last empty field
    auto at = [&](const std::string& name) { return f.at(f.size() - static_cast<size_t>(from_end(name))); };
    if (at("aggregate") == "mean") continue;
    answers += std::stoull(at("lm_answers"));
    prompt_tokens += std::stoull(at("lm_prompt_tokens"));
    cost += std::stod(at("lm_cost"));
  }
  EXPECT_EQ(answers, u.answers());
  EXPECT_EQ(prompt_tokens, u.computed().prompt_tokens);
  EXPECT_NEAR(cost, u.computed().cost, 1e-5);

  // The report's total row.
  const std::string html = mic::core::render_report(dir / "out");
  EXPECT_NE(html.find("<td>all cells</td><td>" + mic::core::thousands(u.model.calls) + "</td><td>" +
                      mic::core::thousands(u.model.answers) + "</td><td>" + mic::core::thousands(u.model.prompt_tokens) +
                      " + " + mic::core::thousands(u.model.completion_tokens) + "</td>"),
            std::string::npos)
      << html;
  EXPECT_NE(html.find("<td>" + dollars(u.model.cost) + "</td><td>" + dollars(u.computed().cost) + "</td></tr>"),
            std::string::npos)
      << html;
}
