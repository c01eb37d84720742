// Experiment files: a YAML matrix of plugin choices expanded into cells, each
// validated against the loaded plugins and resolved to a canonical JSON
// config whose hash names the cell's results. docs/experiments.md is the
// user-facing description of the format; the short version:
//
//   name: paper_table2_offline
//   split: val_seen                 # or splits: [val_seen, train] (an axis)
//   episodes: 200                   # all when absent; N = N evenly spaced; or [instr_id, ...]
//   max_actions: 15
//   training: {r2r_per_path: 1}    # a trainable policy's extra data (runner/experiment_axes.hpp)
//   defaults: {planner: [hli], perceiver: roasp-clip-labels, policy: explorer, seed: 0}
//   matrix:
//     planner: [[hli], [hli, gosp-prior]]
//     seed: [0, 1]
//     policy.params.max_steps: [5, 10]   # any plugin parameter
//   exclude: [{planner: [hli], seed: 1}]
//   include: [{name: oracle, policy: oracle}]
//   baseline: hli                   # the table gives each cell's paired difference to it
//   intervals: {by: scan, resamples: 2000, seed: 0}   # the tables' 95% bootstrap intervals
//
// A cell none of whose plugins declares mic::kUsesSeed is not crossed with
// the seed axis: it runs once (its first seed), and the table says so.
//
// Every error names FILE:LINE:COLUMN (1-based) of the offending YAML node.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "mic/defaults.hpp"
#include "plugins/registry.hpp"
#include "runner/table.hpp"
#include "world/data_root.hpp"
#include "world/environment.hpp"

namespace mic::core {

// A config error; what() reads "FILE:LINE:COLUMN: MESSAGE".
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, const YAML::Mark& mark, const std::string& message);
};

// "FILE:LINE:COLUMN" for a yaml-cpp mark (0-based inside yaml-cpp), or FILE
// alone when the mark is null.
std::string yaml_location(const std::string& file, const YAML::Mark& mark);

// One plugin of a cell, validated against its descriptor.
struct PluginChoice {
  const PluginInfo* info = nullptr;  // owned by the registry
  std::string name;
  mic::Params params;
  nlohmann::json to_json() const;  // {"name", "version", "params"}: what the hash covers
  std::string label() const;       // "sodp", or "sodp(mode=static)" when the config set parameters
  // In a cell's name: the file's `label:`, else the name and those of its
  // non-default parameters in `shown` (the ones that differ between the cells).
  std::string name_label(const std::set<std::string>& shown) const;
  std::string explicit_label;  // the spec's `label:`, "" when none
  // The capabilities of this configuration (mic::Capability bits), from the
  // descriptor's rules and the validated parameters: nothing is constructed.
  unsigned capabilities() const;
  bool has(mic::Capability c) const { return (capabilities() & c) != 0; }
  // How the environment walks this policy's global moves (mic::kMovesOnSeenGraph).
  GlobalMoves global_moves() const { return has(mic::kMovesOnSeenGraph) ? GlobalMoves::kSeenGraph : GlobalMoves::kShortestPath; }
  std::vector<std::string> given_params;  // the keys the config set (for labels only)
  // Parameters the parser resolved for the plugin (a Python plugin's `path`,
  // relative to the file) as the file wrote them: the hash and label use these.
  std::map<std::string, mic::ParamValue> as_written;
};

// Which episodes of the split a cell runs.
struct EpisodeSelection {
  enum class Kind { All, Spread, Ids } kind = Kind::All;
  std::size_t count = 0;         // Spread: N evenly spaced over the split's file order
  std::vector<std::string> ids;  // Ids: these, in this order
  YAML::Mark mark;
  nlohmann::json to_json() const;  // "all" | {"spread": N} | [ids]
};

struct CellConfig {
  std::string name;   // readable: the labels of the values that vary, e.g. "hli+gosp-prior_seed1"
  std::string group;  // the name without the seed part (cells averaged over seeds share it)
  std::string split;
  int max_actions = mic::defaults::kMaxActions;
  // training.synthetic_per_path: synthetic REVERIE-style episodes per path
  // added to a trainable policy's data (training/synthetic_episodes.hpp).
  int train_synthetic = 0;
  // training.r2r_per_path: R2R train instructions per path (the first N, in
  // the training houses) added likewise. Axes: runner/experiment_axes.hpp.
  int train_r2r = 0;
  // training.heldout_scans: train scans held out of a trainable policy's
  // training (its validation split train_heldout).
  int heldout_scans = mic::defaults::kHeldoutScans;
  std::uint64_t seed = 0;
  EpisodeSelection episodes;
  std::vector<PluginChoice> planners;  // the chain, in order
  PluginChoice perceiver;
  std::optional<PluginChoice> demo_selector;
  PluginChoice policy;
  std::optional<PluginChoice> lm;
  // Canonical: every plugin with version, all parameters and the identity of
  // its code (runner/code_identity.hpp), and mic's version; the LM only when a
  // plugin calls it, training keys only for a trainable policy.
  nlohmann::json resolved;
  std::string hash;  // first 16 hex digits of SHA-256(resolved.dump()): names the folder
  // The same of `resolved` without code identity: what the cell asks for. A
  // folder with this key and another hash holds results of other code (stale).
  std::string key;

  // The seed axis's other values, not run: no plugin of the cell uses the seed.
  std::vector<std::uint64_t> seeds_not_crossed;

  std::string folder() const;  // "<name, file-system safe>-<hash>"
  // Whether any plugin of the cell, as configured, has capability `c`.
  bool any_has(mic::Capability c) const;
  // Whether a plugin of the cell (not the LM itself) declares kNeedsLanguageModel.
  bool calls_language_model() const;
  bool reads_oracle() const { return any_has(mic::kReadsOracle); }
  bool reads_annotations() const { return any_has(mic::kReadsAnnotations); }
  bool uses_seed() const { return any_has(mic::kUsesSeed); }
  // "(oracle)" / "(annotations)" / "(oracle, annotations)" or "": what the
  // cell reads, from the resolved capabilities of its plugins.
  std::string marks() const;
};

struct Experiment {
  std::filesystem::path file;
  std::string name;
  DataPaths data;                  // resolved root and sub-paths
  nlohmann::json data_overrides;   // sub-paths the file set (part of every cell's hash)
  std::vector<std::filesystem::path> plugin_path;  // extra folders, resolved
  std::filesystem::path lm_cache;  // the file's `lm_cache:` (resolved), empty when unset
  std::vector<CellConfig> cells;   // expansion order
  TableOptions table;              // `intervals:` and `baseline:` (a cell name, checked)
  std::vector<std::string> warnings;
  std::vector<std::string> overrides;  // the command line's KEY=VALUE, applied in order

  std::vector<std::string> splits() const;  // distinct, in first-use order
};

struct ExperimentOptions {
  std::string data_root;  // --data (wins over the file's data.root, $MIC_DATA and the default)
  // Plugin folders searched before the file's plugin_path (default: the registry's default).
  std::optional<std::vector<std::filesystem::path>> plugin_search_path;
  // --lm: a plugin spec (YAML, e.g. "{name: gpt2, params: {model_dir: /m/gpt2-xl}}") that
  // replaces defaults.lm; errors in it are reported as "--lm:LINE:COLUMN".
  std::string lm_override;
  // KEY=VALUE edits of the file (`mic run FILE episodes=200 matrix.seed=[0,1]`),
  // applied before it is validated; errors name the override. See
  // apply_overrides (experiment_parser.hpp) and docs/experiments.md.
  std::vector<std::string> overrides;
  // A matrix of more cells is refused before it is expanded (each cell costs
  // about 10 KB and its checks): --max-cells raises it.
  std::size_t max_cells = 10000;
};

// Reads, expands and validates an experiment file: unknown keys and axes,
// unknown plugins, bad parameters (via validate_params) and missing episode
// files are ConfigErrors naming the YAML node. `registry` gets the plugin
// folders discovered (the default path, then the file's plugin_path).
Experiment load_experiment(const std::filesystem::path& file, PluginRegistry& registry,
                           const ExperimentOptions& options = {});

// Parses text instead of a file (`file` names it in errors; relative paths
// in it are taken against `base_dir`).
Experiment parse_experiment(const std::string& yaml_text, const std::string& file,
                            const std::filesystem::path& base_dir, PluginRegistry& registry,
                            const ExperimentOptions& options = {});

// The canonical hash of a resolved config (16 hex digits).
std::string config_hash(const nlohmann::json& resolved);

// A name made safe as a folder name: [A-Za-z0-9._+=-] kept, others '-';
// a name over 100 characters is cut to 91 plus '~' and 8 hex digits of its
// hash (file systems refuse names over 255 bytes). The result folders, the
// report's pages and the plugin caches all name folders with it.
std::string folder_safe(const std::string& name);

}  // namespace mic::core
