// Integration: the main job's shipped config (configs/paper_table2_offline.yaml,
// as a user runs it, but on a few val_seen episodes per cell) runs end to end
// on the real data with the real plugins, and every cell's metrics equal the
// official REVERIE definitions computed by reference_scorer.hpp (its own JSON
// reading, Dijkstra and BBox look-ups) on the trajectories the cell wrote.
#include <gtest/gtest.h>

#include <unistd.h>

#include <sstream>

#include "mic/base/io.hpp"
#include "reference_scorer.hpp"
#include "runner/runner.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using namespace mic::world_test;

constexpr int kEpisodesPerCell = 12;

// The shipped file with an episode count added: everything else as shipped.
fs::path shipped_config_on_a_few_episodes(const std::string& name, const fs::path& dir) {
  std::string text = mic::base::read_text(fs::path(MIC_CONFIGS_DIR) / name);
  EXPECT_EQ(text.find("\nepisodes:"), std::string::npos) << name << " sets its episodes: this test would change them";
  const fs::path file = dir / name;
  mic::base::write_atomic(file, text + "\nepisodes: " + std::to_string(kEpisodesPerCell) + "\n");
  return file;
}

void expect_official(const json& m, const RefMetrics& r, const std::string& cell) {
  EXPECT_NEAR(m.at("TL").get<double>(), r.tl, 1e-9) << cell;
  EXPECT_NEAR(m.at("OSR").get<double>(), 100 * r.osr, 1e-9) << cell;
  EXPECT_NEAR(m.at("SR").get<double>(), 100 * r.sr, 1e-9) << cell;
  EXPECT_NEAR(m.at("SPL").get<double>(), 100 * r.spl, 1e-9) << cell;
  EXPECT_NEAR(m.at("RGS").get<double>(), 100 * r.rgs, 1e-9) << cell;
  EXPECT_NEAR(m.at("RGSPL").get<double>(), 100 * r.rgspl, 1e-9) << cell;
}

}  // namespace

TEST(ShippedConfig, PaperTable2OfflineRunsEndToEndWithTheOfficialMetrics) {
  const fs::path dir = fs::temp_directory_path() / ("mic_config_runs_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  mic::core::RunOptions o;
  o.experiment = shipped_config_on_a_few_episodes("paper_table2_offline.yaml", dir);
  o.out = dir / "out";
  o.jobs = 2;
  o.data_root = MIC_TEST_DATA;
  o.cache_root = dir / "cache";
  o.plugin_search_path = std::vector<fs::path>{MIC_TEST_PLUGIN_DIR};
  o.tty = false;
  std::ostringstream log;
  o.log = &log;
  mic::core::PluginRegistry registry;
  const auto result = mic::core::run_experiment(o, registry);
  ASSERT_EQ(result.exit_code(), 0) << log.str();
  ASSERT_EQ(result.cells.size(), 4u) << "the four planner settings of Table 2";

  const std::string data = MIC_TEST_DATA;
  std::map<std::string, RefEpisode> episodes;
  for (auto& e : load_ref_episodes(data, "val_seen")) episodes[e.instr_id] = e;
  std::map<std::string, RefGraph> graphs;
  RefObjects objects(data);
  std::set<std::string> trajectories_seen;
  for (const auto& cell : result.cells) {
    EXPECT_TRUE(cell.finished) << cell.name << ": " << cell.error;
    EXPECT_EQ(cell.failed, 0u) << cell.name;
    const json submission = mic::base::read_json(cell.dir / "submission.json");
    ASSERT_EQ(submission.size(), static_cast<size_t>(kEpisodesPerCell)) << cell.name;
    std::vector<RefEpisode> eps;
    std::vector<std::vector<std::string>> trajectories;
    std::vector<int> predictions;
    for (const auto& s : submission) {
      const RefEpisode& e = episodes.at(s.at("instr_id").get<std::string>());
      eps.push_back(e);
      trajectories.emplace_back();
      for (const auto& step : s.at("trajectory")) trajectories.back().push_back(step.at(0).get<std::string>());
      ASSERT_EQ(trajectories.back().front(), e.path.front()) << cell.name << " " << e.instr_id << " starts elsewhere";
      if (!graphs.count(e.scan)) graphs[e.scan] = load_ref_graph(data, e.scan);
      const auto& t = trajectories.back();
      for (size_t k = 1; k < t.size(); ++k)  // a move to a far node is walked hop by hop
        EXPECT_TRUE(t[k] == t[k - 1] || graphs.at(e.scan).adj.at(t[k - 1]).count(t[k]))
            << cell.name << " " << e.instr_id << ": " << t[k - 1] << " -> " << t[k] << " is no edge";
      // null: the agent stopped without naming an object (never the target).
      predictions.push_back(s.at("predObjId").is_null() ? -1 : s.at("predObjId").get<int>());
    }
    std::string walked;
    for (const auto& t : trajectories)
      for (const auto& v : t) walked += v;
    trajectories_seen.insert(walked);
    const RefMetrics ref = ref_score(eps, trajectories, predictions, graphs, objects);
    expect_official(mic::base::read_json(cell.dir / "metrics.json"), ref, cell.name);
    // A cell that walks nowhere would pass the comparison; this one must act.
    EXPECT_GT(ref.tl, 0.0) << cell.name;
  }
  // The planners change where the explorer goes in at least one cell (a
  // config whose cells ignored their planners would walk alike).
  EXPECT_GT(trajectories_seen.size(), 1u);
  fs::remove_all(dir);
}
