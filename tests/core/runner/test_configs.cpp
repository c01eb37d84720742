// Every ready experiment in configs/ expands and validates against the real
// plugins and the real data (plugin names, parameters, splits), so that a
// config never ships with a typo or a parameter a plugin does not have.
#include <gtest/gtest.h>

#include <filesystem>

#include "runner/experiment.hpp"

namespace {
namespace fs = std::filesystem;

std::vector<fs::path> config_files() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(MIC_CONFIGS_DIR)) {
    if (e.path().extension() == ".yaml") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(Configs, EveryReadyExperimentValidates) {
  const auto files = config_files();
  ASSERT_GE(files.size(), 3u);
  mic::core::PluginRegistry registry;
  mic::core::ExperimentOptions o;
  o.data_root = MIC_TEST_DATA;
  o.plugin_search_path = std::vector<fs::path>{MIC_TEST_PLUGIN_DIR};
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    try {
      const auto ex = mic::core::load_experiment(f, registry, o);
      EXPECT_FALSE(ex.cells.empty());
      EXPECT_TRUE(ex.warnings.empty()) << ex.warnings.front();
      EXPECT_EQ(ex.name, f.stem().string()) << "a config's name is its file name (results/<name>/)";
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

TEST(Configs, PaperTablesHaveThePaperRows) {
  mic::core::PluginRegistry registry;
  mic::core::ExperimentOptions o;
  o.data_root = MIC_TEST_DATA;
  o.plugin_search_path = std::vector<fs::path>{MIC_TEST_PLUGIN_DIR};
  auto names = [&](const std::string& file) {
    std::vector<std::string> n;
    const auto ex = mic::core::load_experiment(fs::path(MIC_CONFIGS_DIR) / file, registry, o);
    for (const auto& c : ex.cells) n.push_back(c.name);
    return n;
  };
  EXPECT_EQ(names("paper_table2.yaml"), (std::vector<std::string>{"hli", "hli+gosp", "hli+sodp", "hli+gosp+sodp"}));
  EXPECT_EQ(names("mic_table2_duet.yaml"), (std::vector<std::string>{"hli", "hli+gosp", "hli+sodp", "hli+gosp+sodp"}));
  EXPECT_EQ(names("paper_table2_offline.yaml"),
            (std::vector<std::string>{"hli", "hli+gosp-prior", "hli+sodp-retrieval", "hli+gosp-prior+sodp-retrieval"}));
  EXPECT_EQ(names("paper_table3.yaml"), (std::vector<std::string>{"baseline", "static", "dynamic"}));
  const auto baselines = mic::core::load_experiment(fs::path(MIC_CONFIGS_DIR) / "baselines.yaml", registry, o);
  ASSERT_EQ(baselines.cells.size(), 3u * 4 + 4);
  EXPECT_EQ(baselines.cells.back().name, "oracle");
  EXPECT_EQ(baselines.cells.back().marks(), "(oracle)");
  EXPECT_EQ(baselines.cells[4].marks(), "(annotations)");
  // Table 2 beside the planners' upper bound: its rows are marked, and compared with hli.
  const auto upper = mic::core::load_experiment(fs::path(MIC_CONFIGS_DIR) / "oracle_plan_val_seen.yaml", registry, o);
  ASSERT_EQ(upper.cells.size(), 7u);
  EXPECT_EQ(upper.table.baseline, "hli");
  EXPECT_EQ(upper.cells[3].marks(), "");
  EXPECT_EQ(upper.cells[6].name, "hli+oracle-plan");
  EXPECT_EQ(upper.cells[6].marks(), "(oracle, annotations)");
}

// The DUET configs fine-tune (init:, no checkpoint:), so every cell is trainable.
TEST(Configs, DuetConfigsFineTuneEveryCell) {
  mic::core::PluginRegistry registry;
  mic::core::ExperimentOptions o;
  o.data_root = MIC_TEST_DATA;
  o.plugin_search_path = std::vector<fs::path>{MIC_TEST_PLUGIN_DIR};
  for (const char* file : {"duet_reverie.yaml", "mic_table2_duet.yaml"}) {
    const auto ex = mic::core::load_experiment(fs::path(MIC_CONFIGS_DIR) / file, registry, o);
    for (const auto& cell : ex.cells) {
      EXPECT_EQ(cell.policy.name, "duet") << file;
      EXPECT_TRUE(cell.policy.has(mic::kTrainable)) << file << " " << cell.name;
    }
  }
}

}  // namespace
