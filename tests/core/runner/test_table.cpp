// The matrix table's numbers (core/runner/table.cpp) on constructed cells:
// each cell's metrics as given, and per seed group the mean and the sample
// standard deviation (n - 1), computed here by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "runner/table.hpp"

namespace {
using nlohmann::json;

json config(const std::string& name, const std::string& planner, int seed, const std::string& group = "") {
  json c = {{"name", name}, {"config", {{"planner", planner}, {"seed", seed}, {"split", "val_seen"}}}};
  if (!group.empty()) c["group"] = group;
  return c;
}

// A summary whose six metrics are `base` + 0, 1, ..., 5 (TL, OSR, ... RGSPL).
json summary(double base, size_t episodes = 10, size_t failed = 0) {
  json m;
  for (size_t k = 0; k < 6; ++k) m[mic::base::kMetrics[k].key] = base + static_cast<double>(k);
  return {{"split", "val_seen"}, {"episodes", episodes}, {"failed_episodes", failed}, {"metrics", m}};
}

}  // namespace

TEST(MatrixTable, SeedGroupsGetTheirMeanAndSampleStdAndOtherCellsDoNot) {
  // Seeds 0, 1, 2 of "hli" with SR 10, 20, 40 (TL 8, 18, 38), one "hli+gosp"
  // cell, and an unfinished seed 3 of "hli" that must not count.
  const auto t = mic::core::make_matrix_table(
      "exp", {{config("hli_seed0", "hli", 0, "hli"), summary(8, 10, 1)},
              {config("gosp_seed0", "hli+gosp", 0, "gosp"), summary(50)},
              {config("hli_seed1", "hli", 1, "hli"), summary(18, 12, 0)},
              {config("hli_seed2", "hli", 2, "hli"), summary(38, 14, 2)},
              {config("hli_seed3", "hli", 3, "hli"), json()}});
  ASSERT_EQ(t.rows.size(), 5u);
  EXPECT_EQ(t.unfinished, std::vector<std::string>{"hli_seed3"});
  EXPECT_EQ(t.rows[0].cell, "hli_seed0");
  EXPECT_EQ(t.rows[1].cell, "gosp_seed0");
  EXPECT_FALSE(t.rows[1].aggregate) << "a group of one gets no mean row";
  EXPECT_DOUBLE_EQ(t.rows[1].mean[2], 52.0);
  EXPECT_EQ(t.rows[3].cell, "hli_seed2");
  const auto& g = t.rows[4];
  ASSERT_TRUE(g.aggregate);
  EXPECT_EQ(g.cell, "hli");
  EXPECT_EQ(g.seeds, 3u);
  EXPECT_EQ(g.episodes, 36u);
  EXPECT_EQ(g.failed, 3u);
  // Mean of 8, 18, 38 = 64 / 3; deviations -40/3, -10/3, 50/3: sum of
  // squares 4200 / 9, over n - 1 = 2: sqrt(700 / 3) = 15.2753 (the
  // population std would be sqrt(1400 / 9) = 12.47).
  for (size_t k = 0; k < 6; ++k) {
    EXPECT_NEAR(g.mean[k], 64.0 / 3 + static_cast<double>(k), 1e-12) << mic::base::kMetrics[k].key;
    EXPECT_NEAR(g.std[k], std::sqrt(700.0 / 3), 1e-12) << mic::base::kMetrics[k].key;
  }
  const std::string md = t.markdown();
  EXPECT_NE(md.find("| **hli** (mean ± std, 3 seeds) | 21.33 ± 15.28 | 22.33 ± 15.28 | 23.33 ± 15.28 | 24.33 ± 15.28 | "
                    "25.33 ± 15.28 | 26.33 ± 15.28 | 36 | 3 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| hli_seed1 | 18.00 | 19.00 | 20.00 | 21.00 | 22.00 | 23.00 | 12 | 0 |"), std::string::npos) << md;
  EXPECT_NE(md.find("Not finished (no results yet): hli_seed3;"), std::string::npos) << md;
  const std::string csv = t.csv();
  EXPECT_NE(csv.find("hli,,val_seen,mean,3,36,3,21.3333,22.3333,23.3333,24.3333,25.3333,26.3333,15.2753,15.2753,15.2753,"
                     "15.2753,15.2753,15.2753,0,0,0,"),  // then the intervals' and the baseline's columns
            std::string::npos)
      << csv;
  EXPECT_NE(csv.find("gosp_seed0,,val_seen,,1,10,0,50.0000,51.0000,52.0000,53.0000,54.0000,55.0000,,,,,,,0,0,0,"),
            std::string::npos)
      << csv;
}

TEST(MatrixTable, TwoSeedsOfEqualMetricsHaveZeroStdAndMarksCarryOver) {
  json a = config("o_seed0", "hli", 0, "o"), b = config("o_seed1", "hli", 1, "o");
  a["marks"] = b["marks"] = "(oracle)";
  const auto t = mic::core::make_matrix_table("exp", {{a, summary(5)}, {b, summary(5)}});
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[2].marks, "(oracle)");
  for (size_t k = 0; k < 6; ++k) {
    EXPECT_DOUBLE_EQ(t.rows[2].mean[k], 5.0 + static_cast<double>(k));
    EXPECT_EQ(t.rows[2].std[k], 0.0);
  }
  EXPECT_NE(t.markdown().find("| **o** (mean ± std, 2 seeds) (oracle) | 5.00 ± 0.00 |"), std::string::npos) << t.markdown();
}

TEST(MatrixTable, LmTotalsFromSummariesAreTabulatedAndSummedOverSeeds) {
  auto with_lm = [](json s, std::uint64_t model_answers, std::uint64_t cache_answers, std::uint64_t tokens) {
    s["lm"] = {{"model", {{"answers", model_answers}, {"calls", model_answers}, {"prompt_tokens", tokens},
                          {"completion_tokens", 2 * model_answers}, {"uncounted", 0}, {"priced", 0}, {"cost", 0.0},
                          {"seconds", 1.0}}},
               {"cache", {{"answers", cache_answers}, {"calls", cache_answers}, {"prompt_tokens", 10 * cache_answers},
                          {"completion_tokens", 2 * cache_answers}, {"uncounted", 0}, {"priced", 0}, {"cost", 0.0},
                          {"seconds", 0.0}}}};
    return s;
  };
  const auto t = mic::core::make_matrix_table("exp", {{config("g_seed0", "gosp", 0, "g"), with_lm(summary(1), 4, 0, 40)},
                                                      {config("g_seed1", "gosp", 1, "g"), with_lm(summary(1), 1, 3, 10)}});
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[0].lm_answers, 4u);
  EXPECT_EQ(t.rows[0].lm_prompt_tokens, 40u);
  EXPECT_EQ(t.rows[1].lm_answers, 4u) << "model and cache answers together";
  EXPECT_EQ(t.rows[1].lm_prompt_tokens, 40u);
  EXPECT_EQ(t.rows[1].lm_completion_tokens, 8u);
  EXPECT_EQ(t.rows[2].lm_answers, 8u);
  EXPECT_EQ(t.rows[2].lm_prompt_tokens, 80u);
  const std::string csv = t.csv();
  EXPECT_NE(csv.find(",lm_answers,lm_prompt_tokens,lm_completion_tokens,lm_cost,TL_lo,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",4,40,8,,"), std::string::npos) << csv << "unpriced: no cost";
  EXPECT_NE(csv.find(",8,80,16,,"), std::string::npos) << csv;

  // Priced: lm_cost is every answer's cost as first computed, the cache's
  // answers included (issue 29 item 6), so it does not depend on the cache.
  auto priced = [&](std::uint64_t model_answers, std::uint64_t cache_answers) {
    json s = with_lm(summary(1), model_answers, cache_answers, 10 * model_answers);
    s["lm"]["model"]["priced"] = model_answers;
    s["lm"]["model"]["cost"] = 0.25 * static_cast<double>(model_answers);
    s["lm"]["cache"]["priced"] = cache_answers;
    s["lm"]["cache"]["cost"] = 0.25 * static_cast<double>(cache_answers);
    return s;
  };
  const auto p = mic::core::make_matrix_table("exp", {{config("g_seed0", "gosp", 0, "g"), priced(4, 0)},
                                                      {config("g_seed1", "gosp", 1, "g"), priced(1, 3)}});
  EXPECT_DOUBLE_EQ(p.rows[0].lm_cost, 1.0);
  EXPECT_DOUBLE_EQ(p.rows[1].lm_cost, 1.0) << "the same answers, whoever paid";
  EXPECT_DOUBLE_EQ(p.rows[2].lm_cost, 2.0);
  EXPECT_NE(p.csv().find(",4,40,8,1.000000,"), std::string::npos) << p.csv();
  EXPECT_NE(p.csv().find(",8,80,16,2.000000,"), std::string::npos) << p.csv();
}
