// A run's output folder: which cells run which episodes there (CellPlan),
// its manifest (experiment.json), and what a dry run or a read-only finished
// folder reports. Used by run_experiment (runner.cpp).
#pragma once

#include <filesystem>
#include <ostream>
#include <vector>

#include <nlohmann/json.hpp>

#include "runner/experiment.hpp"
#include "runner/runner.hpp"
#include "world/world.hpp"

namespace mic::core {

// What one cell runs in this folder.
struct CellPlan {
  const CellConfig* cell = nullptr;
  std::vector<const Episode*> episodes;  // the whole cell, canonical order
  std::vector<const Episode*> share;     // this shard's slice
  std::filesystem::path dir;             // the cell's folder
  nlohmann::json config;                 // its config.json
  // Folders of the same cell (same key) made by other code, each with what
  // changed ("FOLDER: planner hli's library changed (...)"); kept, not used.
  std::vector<std::string> superseded;
  std::string stale;  // --reuse-stale: why the reused folder `dir` is stale ("" when it is not)
  // Why the episodes in `dir` were run with a stale model (its model.json;
  // "" when they were not): without --reuse-stale the folder is set aside.
  std::string stale_model;
};

// <cell folder>/model.json of a trainable cell: the model folder its episodes
// ran with and, when --reuse-stale handed it a model trained by other code,
// why ({"dir": ..., "stale": ...}). Why its model is stale ("" when it is not
// or there is no record).
std::string stale_model(const std::filesystem::path& cell_dir);
// Records the cell's model in model.json; an error ("" when none) when the
// `logged` episodes already in the folder ran with another model folder.
std::string record_model(const std::filesystem::path& cell_dir, const PolicyModel& model, std::size_t logged);

// results/<experiment name> unless --out gives one; a shard's own subfolder.
std::filesystem::path output_folder(const RunOptions& opt, const Experiment& ex);
// The folder must hold this kind of run (same sharding), or nothing yet.
void check_manifest(const RunOptions& opt, const std::filesystem::path& out);
// Every cell's episodes (and this shard's share of them), folder and config;
// warns once per split when `episodes: N` exceeds it.
std::vector<CellPlan> make_plans(const Experiment& ex, const World& world, const RunOptions& opt,
                                 const std::filesystem::path& out, std::ostream& log);
// --rerun, and (without --reuse-stale) a folder whose episodes ran with a
// stale model: renames the cell's folder <folder>.superseded-N (kept), so
// that the cell runs anew.
void set_aside_for_rerun(std::vector<CellPlan>& plans, const RunOptions& opt, std::ostream& log);
// experiment.json; notes cell folders that belong to no cell of this experiment.
void write_manifest(const Experiment& ex, const RunOptions& opt, const std::filesystem::path& out,
                    const std::vector<CellPlan>& plans, std::ostream& log);
// Episodes of a plan's share that its log lacks (invalid records count as missing).
size_t pending_episodes(const CellPlan& p);
// Cuts a torn last line off a finished cell's log.
void repair_finished_log(const std::filesystem::path& log_file);
void dry_run_report(const std::vector<CellPlan>& plans, const RunOptions& opt, std::ostream& log);
// A finished run in a folder this process cannot write: only the table can be had.
bool read_only_finished(const std::vector<CellPlan>& plans, const RunOptions& opt, const std::filesystem::path& out);

}  // namespace mic::core
