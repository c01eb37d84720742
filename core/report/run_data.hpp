// A run's output folder read for the report pages: its cells (config,
// episode records in config order) and the world they ran on.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "records/episode_record.hpp"
#include "world/world.hpp"

namespace mic::core::report {

// An episode as its pages show it: the record, and per prompt what the page
// lists beside its text (token counts; cost and seconds where the record
// kept timings), in the order of the keys.
struct EpisodeEntry {
  EpisodeRecord record;
  std::vector<nlohmann::json> prompt_extras;
};

struct CellRun {
  std::string name, folder, group, split, marks;
  nlohmann::json config;  // config.json
  std::vector<EpisodeEntry> episodes;  // in the config's episode order (those finished)
  std::map<std::string, size_t> by_id;  // instr_id -> index into episodes
  const EpisodeEntry* find(const std::string& instr_id) const;
};

struct RunData {
  std::filesystem::path dir;
  std::string experiment;
  std::string data_root;  // as the run recorded it ("" when it did not)
  std::vector<CellRun> cells;
};

// Reads experiment.json and every cell folder it names (a cell without
// config.json is left out). `only_folder` non-empty: that cell only.
RunData load_run(const std::filesystem::path& dir, const std::string& only_folder = "");
// One cell folder's config.json and episodes.jsonl.
CellRun load_cell(const std::filesystem::path& cell_dir);

// The world the cells ran on: --data (`data_root`), else the root the run
// recorded when it still exists, else the default; the cells' file
// overrides; their splits.
// `cache_dir` is the world cache root ("" = the default, world_cache.hpp).
std::shared_ptr<const World> load_world(const RunData& run, const std::string& data_root, const std::string& cache_dir = "");

}  // namespace mic::core::report
