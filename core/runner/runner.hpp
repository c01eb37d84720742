// Runs an experiment: every cell's episodes on a thread pool, through the one
// episode loop (episode_loop.hpp), logged durably (results_store.hpp), scored
// and tabled. Results do not depend on --jobs: each worker has its own
// planners and policy, plugins seed per episode (mic::key_seed of the episode key) and the
// outputs are written in the split's order, whatever order episodes finish in.
//
// Resume is automatic: a cell whose folder (found by config hash, which
// covers the code identity of its plugins) is finished is not recomputed, and
// one that is part done runs only what its log lacks. Results of the same
// cell made by other code are stale: said, kept, and run again.
// --shard K/N runs the K-th of N round-robin slices of the (cell, episode)
// list; `mic merge` joins the shard folders (merge.hpp).
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "lm/batching_language_model.hpp"
#include "lm/cached_language_model.hpp"
#include "lm/lm_usage.hpp"
#include "plugins/registry.hpp"
#include "runner/cell_context.hpp"
#include "runner/experiment.hpp"

namespace mic::core {

struct Shard {
  int index = 1;  // 1-based
  int count = 1;
  bool active() const { return count > 1; }
  bool owns(std::size_t item) const { return static_cast<int>(item % count) == index - 1; }
  std::string text() const { return std::to_string(index) + "/" + std::to_string(count); }
};
// "K/N" with 1 <= K <= N; throws std::invalid_argument saying what is expected.
Shard parse_shard(const std::string& text);

// The model a trainable cell runs with (RunOptions::prepare_policy).
struct PolicyModel {
  PolicyModel(std::filesystem::path dir, std::string stale = "") : dir(std::move(dir)), stale(std::move(stale)) {}
  std::filesystem::path dir;
  // Why the model is stale ("" when it is not): --reuse-stale handed the cell
  // a model trained by other code. The cell's folder records it (model.json)
  // and its row is marked (stale).
  std::string stale;
};

struct RunOptions {
  std::filesystem::path experiment;
  std::filesystem::path out;     // default: results/<experiment name>[/shard-K-of-N]
  int jobs = 0;                  // 0: one per hardware thread
  bool require_resume = false;   // --resume: fail unless `out` holds this experiment already
  bool dry_run = false;          // validate, list the cells and what is left to run, run nothing
  // A cell whose folder holds results of other code (the same cell key,
  // another code identity: code_identity.hpp) runs again into a new folder,
  // unless --reuse-stale: then the newest finished such folder is tabled, its
  // row marked "(stale)". --rerun CELL runs a cell anew (its folder renamed
  // <folder>.superseded-N, kept).
  bool reuse_stale = false;
  std::vector<std::string> rerun;
  Shard shard;
  std::string data_root;         // --data
  std::string lm_override;       // --lm: replaces the file's defaults.lm
  std::vector<std::string> overrides;  // KEY=VALUE edits of the file (ExperimentOptions::overrides)
  std::size_t max_cells = 10000;  // --max-cells: a larger matrix is refused (ExperimentOptions)
  std::filesystem::path cache_root;  // plugins' caches; default default_cache_root()
  std::filesystem::path lm_cache;    // default: the file's lm_cache, else <cache root>/lm_cache.sqlite
  // --lm-batch/--lm-batch-window-ms: coalesce concurrent episodes' prompts
  // (core/lm/batching_language_model.hpp); cells with a language model then
  // run max(jobs, 2 x max_batch) episodes at once.
  LmBatchingOptions lm_batching;
  std::optional<std::vector<std::filesystem::path>> plugin_search_path;  // default: the registry's
  std::ostream* log = nullptr;       // messages and progress; default std::cerr
  std::optional<bool> tty;           // the progress bar; default: whether stderr is a terminal
  int crash_notify_fd = -1;  // see install_crash_handlers (crash_journal.hpp); set by a supervising `mic run`
  // How the supervised process before this one ended when it did not end by
  // itself ("exit status 0", "killed by signal 9 (SIGKILL)"): episodes and
  // cell starts its crash journal left in flight are then reported, not rerun.
  std::string previous_end;
  const std::atomic<bool>* stop = nullptr;  // set (e.g. by SIGINT): finish the episodes in flight, then return
  // Called before a cell runs whose policy, as configured, has capability
  // kTrainable: returns the folder of the cell's model, given to the policy as
  // PluginContext::model_dir(); `mic run` sets it from core/training (which
  // the runner cannot depend on), training the model first when it is
  // missing unless --no-train. It throws when the model cannot be had.
  std::function<PolicyModel(const CellConfig&, const DataPaths&, LanguageModelPool&)> prepare_policy;
};

struct CellOutcome {
  std::string name;
  std::filesystem::path dir;
  std::size_t episodes = 0;  // this run's share of the cell (its shard slice)
  std::size_t reused = 0;    // already in the log
  std::size_t ran = 0;
  std::size_t failed = 0;    // episodes that ended in an error (counted, kept)
  std::size_t unfinished = 0;  // episodes an infrastructure failure ended: not kept, rerun next time
  std::string infrastructure;  // the first such failure (then the cell stopped)
  bool finished = false;     // every episode of the share is logged
  std::string error;         // the cell could not run (e.g. a model's weights are missing)
  LmUsage lm;                // the LM calls of the episodes this run ran (not of reused ones)
};

struct RunResult {
  std::filesystem::path out;
  std::vector<CellOutcome> cells;
  bool interrupted = false;
  LmCacheStats lm;
  LmUsage lm_usage;   // the LM calls of this run's episodes, over every cell
  std::string table;  // the Markdown table, when every cell is finished (not for shards)
  // 0 when every cell finished, 130 when interrupted, 1 when a cell failed.
  int exit_code() const;
};

// Throws (ConfigError, InputError, std::runtime_error) before running
// anything when the experiment does not validate or the data is missing.
RunResult run_experiment(const RunOptions& options, PluginRegistry& registry);

}  // namespace mic::core
