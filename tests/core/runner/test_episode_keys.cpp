// Opaque episode keys: no string a non-oracle plugin is given names the
// target object (checked through the real loader with probe plugins that
// record every string they receive); seeds are those of the official ids;
// the oracle reads ground truth by key; records keep the official ids.
#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "mic/episode_key.hpp"
#include "runner/runner.hpp"
#include "runner_test_support.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

TEST(EpisodeKeys, CarryTheSeedOfTheOfficialIdButNotTheId) {
  for (std::uint64_t seed : {0ull, 1ull, 17ull, 123456789ull}) {
    const std::string key = mic::episode_key("4046_12_0", seed);
    EXPECT_EQ(key.find("4046"), std::string::npos) << key;
    EXPECT_EQ(key.find("_12"), std::string::npos) << key;
    EXPECT_EQ(mic::key_seed(seed, key), mic::episode_seed(seed, "4046_12_0")) << "seeds stay those of the official id";
    EXPECT_NE(mic::key_seed(seed + 1, key), mic::episode_seed(seed, "4046_12_0")) << "another seed, another stream";
  }
  EXPECT_NE(mic::episode_key("4046_12_0", 0), mic::episode_key("4046_12_1", 0));
  EXPECT_EQ(mic::key_seed(3, "not a key"), mic::episode_seed(3, "not a key"));
}

TEST(EpisodeKeys, NoStringAPluginReceivesNamesTheTargetObject) {
  auto dir = mic::testing::scratch("episode_keys");
  const fs::path planner_out = dir / "planner.txt", policy_out = dir / "policy.txt";
  const fs::path file = dir / "exp.yaml";
  mic::testing::write_file(file, mic::testing::fixture_header(dir) +
                                     "defaults: {planner: [hli, {name: test-probe-planner, params: {out: " +
                                     planner_out.string() + "}}], perceiver: test-rooms, policy: {name: test-probe-policy, "
                                     "params: {out: " + policy_out.string() + "}}}\n"
                                     "matrix:\n  policy.params.out: [" + policy_out.string() + ", " +
                                     (dir / "policy2.txt").string() + "]\n  seed: [0, 5]\n");
  std::ostringstream log;
  mic::core::PluginRegistry registry;
  const auto result =
      mic::core::run_experiment(mic::testing::fixture_run_options(dir, file, "out", 2, log), registry);
  ASSERT_EQ(result.exit_code(), 0) << log.str();
  // The official ids, from the records (which keep them), and what names each target: "{path_id}_{objId}".
  std::set<std::string> targets;
  for (const auto& c : result.cells) {
    for (const auto& r : mic::core::read_episode_log(c.dir / "episodes.jsonl")) {
      const std::string& id = r.instr_id;
      targets.insert(id.substr(0, id.rfind('_')));
    }
  }
  ASSERT_EQ(targets.size(), 6u);
  size_t keys = 0;
  ASSERT_EQ(result.cells.size(), 2u);
  for (const fs::path& f : {planner_out, policy_out, dir / "policy2.txt"}) {
    std::ifstream in(f);
    size_t lines = 0;
    for (std::string line; std::getline(in, line); ++lines) {
      for (const auto& t : targets) EXPECT_EQ(line.find(t), std::string::npos) << f << ": '" << line << "' names " << t;
      keys += line.rfind("ep", 0) == 0 && line.size() >= 20;
    }
    EXPECT_GT(lines, 100u) << f;
  }
  EXPECT_EQ(keys, 4u * 12u) << "each plugin saw each episode's key once (the planner in both cells)";
}

TEST(EpisodeKeys, TheOracleReadsGroundTruthByKey) {
  auto dir = mic::testing::scratch("episode_keys_oracle");
  const fs::path file = dir / "exp.yaml";
  mic::testing::write_file(file, mic::testing::fixture_header(dir) + "defaults: {seed: 3, perceiver: test-rooms, policy: oracle}\n");
  std::ostringstream log;
  mic::core::PluginRegistry registry;
  const auto result =
      mic::core::run_experiment(mic::testing::fixture_run_options(dir, file, "out", 1, log), registry);
  ASSERT_EQ(result.exit_code(), 0) << log.str();
  const json metrics = mic::base::read_json(result.cells[0].dir / "metrics.json");
  EXPECT_DOUBLE_EQ(metrics["SR"].get<double>(), 100.0) << metrics.dump();
  EXPECT_EQ(mic::base::read_json(result.cells[0].dir / "submission.json")[0]["instr_id"], "100_13_0");
}

}  // namespace
