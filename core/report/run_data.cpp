#include "report/run_data.hpp"

#include <algorithm>

#include "mic/base/io.hpp"
#include "records/episode_log.hpp"
#include "world/parallel.hpp"

namespace mic::core::report {

namespace fs = std::filesystem;
using nlohmann::json;

const EpisodeEntry* CellRun::find(const std::string& instr_id) const {
  auto it = by_id.find(instr_id);
  return it == by_id.end() ? nullptr : &episodes[it->second];
}

namespace {
// What the episode page shows of each prompt beside its text, in the
// record's words: its token counts and, where the record kept timings, its
// cost and seconds.
EpisodeEntry entry_of(EpisodeRecord record) {
  EpisodeEntry e;
  for (const auto& p : record.prompts) {
    json extra = {{"prompt_tokens", p.prompt_tokens}, {"completion_tokens", p.completion_tokens}};
    if (record.has_timings) {
      extra["cost"] = p.cost;
      extra["seconds"] = p.seconds;
    }
    e.prompt_extras.push_back(std::move(extra));
  }
  e.record = std::move(record);
  return e;
}
}  // namespace

CellRun load_cell(const fs::path& cell_dir) {
  CellRun c;
  c.folder = cell_dir.filename().string();
  c.config = base::read_json(cell_dir / "config.json");
  c.name = c.config.at("name").get<std::string>();
  c.group = c.config.value("group", c.name);
  c.marks = c.config.value("marks", "");
  c.split = c.config.at("config").at("split").get<std::string>();
  std::map<std::string, EpisodeEntry> by_id;
  for (auto& r : read_episode_log(cell_dir / "episodes.jsonl")) {
    std::string id = r.instr_id;
    by_id.emplace(std::move(id), entry_of(std::move(r)));
  }
  for (const auto& id : c.config.at("episode_ids")) {
    auto it = by_id.find(id.get<std::string>());
    if (it == by_id.end()) continue;
    c.by_id.emplace(it->first, c.episodes.size());
    c.episodes.push_back(std::move(it->second));
  }
  return c;
}

RunData load_run(const fs::path& dir, const std::string& only_folder) {
  RunData run;
  run.dir = dir;
  const json manifest = base::read_json(dir / "experiment.json");
  run.experiment = manifest.value("experiment", "");
  run.data_root = manifest.value("data_root", "");
  std::vector<std::string> folders;
  for (const auto& c : manifest.at("cells")) {
    const std::string folder = c.at("folder").get<std::string>();
    if (!only_folder.empty() && folder != only_folder) continue;
    if (fs::exists(dir / folder / "config.json")) folders.push_back(folder);
  }
  run.cells.resize(folders.size());
  parallel_for(folders.size(), [&](size_t i) { run.cells[i] = load_cell(dir / folders[i]); });
  if (!only_folder.empty() && run.cells.empty()) {
    throw base::InputError((dir / "experiment.json").string(), "cells", "a cell in folder " + only_folder +
                                                                            " with a config.json (not part of this run?)");
  }
  return run;
}

std::shared_ptr<const World> load_world(const RunData& run, const std::string& data_root, const std::string& cache_dir) {
  const bool recorded = data_root.empty() && !run.data_root.empty() && fs::is_directory(run.data_root);
  DataPaths data = DataPaths::under(recorded ? fs::path(run.data_root) : DataPaths::default_root(data_root));
  std::vector<std::string> splits;
  for (const auto& cell : run.cells) {
    if (cell.config.at("config").contains("data")) {
      for (const auto& [k, v] : cell.config["config"]["data"].items()) data.files[k] = v.get<std::string>();
    }
    if (std::find(splits.begin(), splits.end(), cell.split) == splits.end()) splits.push_back(cell.split);
  }
  WorldCacheOptions cache;
  cache.root = cache_dir;
  return World::load(data, splits, false, cache);
}

}  // namespace mic::core::report
