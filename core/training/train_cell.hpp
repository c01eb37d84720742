// Training the policy of an experiment cell (`mic train`, and the runner
// when a cell's model is missing). The cell's planner chain, perceiver, LM
// and demonstration selector are built as the runner builds them
// (CellContext); the model is trained on REVERIE train for that planner
// setting, as the paper trains each ablation row, and cached by the hash of
// everything that shapes it.
#pragma once

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "mic/training.hpp"
#include "plugins/registry.hpp"
#include "runner/cell_context.hpp"
#include "runner/experiment.hpp"
#include "runner/runner.hpp"
#include "world/world.hpp"

namespace mic::core {

struct TrainCellOptions {
  std::filesystem::path out;         // checkpoint folder; default: default_model_dir()
  std::filesystem::path cache_root;  // plugins' caches; default: default_cache_root()
  std::string device = "auto";       // cpu, cuda, auto
  int threads = 2;
  bool evaluate = true;  // score the selected model on val_seen through the episode loop
  bool train = true;     // false (`mic run --no-train`): an unfinished model is an error, not trained
  // A model folder of the same cell trained by other code (same training
  // config but for code identity, runner/code_identity.hpp) is said and
  // trained anew beside it; with `reuse_stale` (`mic run --reuse-stale`) it is
  // used instead.
  bool reuse_stale = false;
  std::ostream* log = nullptr;  // where that is said; default std::cerr
};

// What a cell's trained model depends on: the cell's resolved config without
// its evaluation split and episode selection, plus the training data (train
// and the cell's held-out scan count, given here even at its default, so that
// model folders keep the key they had when it was `--heldout-scans N`).
nlohmann::json training_config(const CellConfig& cell);
// SHA-256 hex of training_config(...).dump().
std::string training_hash(const CellConfig& cell);
// <cache root>/models/<policy>-<first 16 hex digits of the training hash>
// (the hash covers the code identity of the cell's plugins).
std::filesystem::path default_model_dir(const CellConfig& cell, const std::filesystem::path& cache_root);

struct TrainCellResult {
  std::filesystem::path dir;  // the model folder (the policy's PluginContext::model_dir())
  std::string stale;          // --reuse-stale: why `dir` holds a model trained by other code ("" when it does not)
  bool evaluated = false;
  mic::NavMetrics val_seen;   // of the selected model, through the episode loop
  double minutes = 0;         // wall time of training (and evaluation)
};

// The cell's policy does not implement mic::Trainable.
class NotTrainableError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Trains the cell's policy into its model folder (the policy's
// PluginContext::model_dir()); a finished model is only loaded (and scored
// when `evaluate`). Throws NotTrainableError when the policy, as configured,
// lacks mic::kTrainable. `world` must hold train and val_seen. Resumes an
// interrupted run in the same folder.
TrainCellResult train_cell(const CellConfig& cell, const DataPaths& data, std::shared_ptr<const World> world,
                           PluginRegistry& registry, LanguageModelPool& lms, const TrainCellOptions& options);

// What `mic run` sets as RunOptions::prepare_policy: the cell's model folder
// (default_model_dir), trained first when missing or unfinished (unless
// options.train is false: then an unfinished model is an error). Loads train
// + val_seen once.
std::function<PolicyModel(const CellConfig&, const DataPaths&, LanguageModelPool&)> model_preparer(
    PluginRegistry& registry, TrainCellOptions options);

}  // namespace mic::core
