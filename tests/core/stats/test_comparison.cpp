// runner/comparison and the table's intervals and baseline column on
// constructed per-episode scores, counted here by hand.
#include <gtest/gtest.h>

#include "runner/comparison.hpp"
#include "runner/table.hpp"

namespace {
using nlohmann::json;
using mic::core::EpisodeScores;

// n episodes over `scans` houses; episode i succeeds when success(i).
template <class F>
json summary_of(std::size_t n, std::size_t scans, F success, double tl = 10) {
  json per = json::array();
  double sr = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool s = success(i);
    sr += s;
    per.push_back({{"instr_id", "ep" + std::to_string(i)}, {"scan", "scan" + std::to_string(i % scans)},
                   {"trajectory_length", tl + static_cast<double>(i % 3)}, {"success", s}, {"oracle_success", s},
                   {"rgs", false}, {"spl", s ? 0.5 : 0.0}, {"rgspl", 0.0}});
  }
  json m = {{"TL", tl + 1}, {"OSR", 100 * sr / n}, {"SR", 100 * sr / n}, {"SPL", 50 * sr / n}, {"RGS", 0.0}, {"RGSPL", 0.0}};
  return {{"split", "val_seen"}, {"episodes", n}, {"failed_episodes", 0}, {"metrics", m}, {"per_episode", per}};
}

json config(const std::string& name, int seed, const std::string& planner = "hli") {
  json ids = json::array();
  for (int i = 0; i < 40; ++i) ids.push_back("ep" + std::to_string(i));
  return {{"name", name}, {"group", planner}, {"episode_ids", ids},
          {"config", {{"planner", planner}, {"seed", seed}, {"split", "val_seen"}}}};
}
}  // namespace

TEST(Comparison, McNemarCountsDiscordantEpisodesAndTheDifferenceIsBMinusA) {
  // A solves episodes 0..9, B solves 5..19: A only 5, B only 10.
  const auto a = EpisodeScores::of_summary(summary_of(40, 8, [](size_t i) { return i < 10; }), "a");
  const auto b = EpisodeScores::of_summary(summary_of(40, 8, [](size_t i) { return i >= 5 && i < 20; }), "b");
  mic::core::stats::BootstrapOptions o;
  o.resamples = 500;
  const auto c = mic::core::compare_scores("A", a, "B", b, o);
  EXPECT_EQ(c.episodes, 40u);
  EXPECT_EQ(c.scans, 8u);
  const auto& sr = c.metrics[2];
  EXPECT_EQ(sr.a_only, 5u);
  EXPECT_EQ(sr.b_only, 10u);
  EXPECT_DOUBLE_EQ(sr.a, 25.0);
  EXPECT_DOUBLE_EQ(sr.b, 37.5);
  EXPECT_DOUBLE_EQ(sr.diff, 12.5);
  EXPECT_DOUBLE_EQ(sr.p, mic::core::stats::mcnemar_exact_p(5, 10));
  EXPECT_LE(sr.ci.lo, sr.diff);
  EXPECT_GE(sr.ci.hi, sr.diff);
  // TL is equal episode by episode: a zero difference, a point interval.
  EXPECT_DOUBLE_EQ(c.metrics[0].diff, 0.0);
  EXPECT_DOUBLE_EQ(c.metrics[0].ci.lo, 0.0);
  EXPECT_EQ(c.metrics[0].p, 1.0);
  const json j = c.to_json();
  EXPECT_EQ(j["metrics"]["SR"]["test"], "exact McNemar");
  EXPECT_EQ(j["metrics"]["SPL"]["test"], "paired bootstrap");
  EXPECT_EQ(j["metrics"]["SR"]["discordant"]["b_only"], 10);
  EXPECT_NE(c.text().find("A only 5, B only 10"), std::string::npos) << c.text();
}

TEST(Comparison, PairsOnlySharedEpisodesAndRefusesNone) {
  auto s = summary_of(10, 2, [](size_t i) { return i % 2 == 0; });
  const auto a = EpisodeScores::of_summary(s, "a");
  s["per_episode"].erase(0);
  const auto b = EpisodeScores::of_summary(s, "b");
  const auto c = mic::core::compare_scores("A", a, "B", b, {});
  EXPECT_EQ(c.episodes, 9u);
  EXPECT_EQ(c.unpaired, 1u);
  for (auto& e : s["per_episode"]) e["instr_id"] = "other" + e["instr_id"].get<std::string>();
  EXPECT_THROW(mic::core::compare_scores("A", a, "B", EpisodeScores::of_summary(s, "b"), {}), std::runtime_error);
}

TEST(MatrixTable, IntervalsSeedGroupsOfDistinctEpisodesAndTheBaselineColumn) {
  mic::core::TableOptions options;
  options.intervals.resamples = 500;
  options.baseline = "hli_seed0";
  auto base = [](size_t i) { return i < 4; };
  auto better = [](size_t i) { return i < 30; };  // B only 26: significant
  const auto t = mic::core::make_matrix_table(
      "exp", {{config("hli_seed0", 0), summary_of(40, 8, base)},
              {config("hli_seed1", 1), summary_of(40, 8, base)},
              {config("big", 0, "big"), summary_of(40, 8, better)}},
      options);
  ASSERT_EQ(t.rows.size(), 4u);
  const auto& g = t.rows[2];
  ASSERT_TRUE(g.aggregate);
  EXPECT_EQ(g.episodes, 40u) << "two seeds of the same 40 episodes are 40 distinct episodes";
  EXPECT_TRUE(g.has_interval);
  EXPECT_TRUE(t.rows[0].has_interval);
  EXPECT_LE(t.rows[0].ci[2].lo, 10.0);
  EXPECT_GE(t.rows[0].ci[2].hi, 10.0);
  EXPECT_FALSE(t.rows[0].has_baseline_difference) << "the baseline is not compared with itself";
  EXPECT_TRUE(t.rows[1].has_baseline_difference);
  ASSERT_TRUE(t.rows[3].has_baseline_difference);
  EXPECT_EQ(t.comparisons, 12u) << "two rows x six metrics";
  EXPECT_DOUBLE_EQ(t.rows[3].vs_baseline.diff[2], 65.0);
  EXPECT_TRUE(t.rows[3].vs_baseline.significant(2));
  EXPECT_FALSE(t.rows[1].vs_baseline.significant(2)) << "the same scores";
  const std::string md = t.markdown();
  EXPECT_NE(md.find("| hli_seed0 | 11.00 [10."), std::string::npos) << md;
  EXPECT_NE(md.find("cluster bootstrap by scan, 500 resamples, seed 0"), std::string::npos) << md;
  EXPECT_NE(md.find("| big | "), std::string::npos) << md;
  EXPECT_NE(md.find("+65.00 ["), std::string::npos) << md;
  EXPECT_NE(md.find("] *"), std::string::npos) << md;
  const json j = t.to_json();
  EXPECT_EQ(j["rows"][3]["SR"]["vs_baseline"]["test"], "exact McNemar");
  EXPECT_EQ(j["options"]["baseline"], "hli_seed0");
}

TEST(MatrixTable, ACellThatUsesNoSeedSaysSoAndOldSummariesHaveNoInterval) {
  json c = config("explorer", 0);
  c["seeds_not_crossed"] = {1, 2};
  json old = summary_of(40, 8, [](size_t i) { return i < 4; });
  for (auto& e : old["per_episode"]) e.erase("scan");
  const auto t = mic::core::make_matrix_table("exp", {{c, old}});
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_FALSE(t.rows[0].has_interval);
  const std::string md = t.markdown();
  EXPECT_NE(md.find("explorer (seed unused: one run for seeds 1, 2 too)"), std::string::npos) << md;
  EXPECT_NE(md.find("predates per-episode scans"), std::string::npos) << md;
}
