// The axes of an experiment file, declared once: what `defaults:`, `matrix:`,
// `include:` and `exclude:` can set, besides KIND.params.NAME. The parser
// (known names, integer ranges), the resolved config (the hash), cell names,
// command-line overrides, the Python module (mic.experiment_axes()) and the
// test that keeps docs/experiments.md in step all read this table.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "runner/experiment.hpp"

namespace mic::core {

// What a value of the axis is.
enum class AxisKind { kPluginChain, kPlugin, kSplit, kInteger };

// Which cells' hash the axis enters (its key in the resolved config).
enum class AxisHash {
  kAlways,
  kLanguageModelCells,  // only where a plugin declares kNeedsLanguageModel
  kTrainableWhenSet,    // only where the policy is trainable and the value is not the default
};

struct ExperimentAxis {
  std::string name;           // as the file writes it: "seed", "training.r2r_per_path"
  AxisKind kind;
  std::string type;           // in words, for errors and the docs
  std::string default_value;  // as YAML; "" when the axis is required
  AxisHash hash;
  std::string hash_key;       // its key in config.json (kept as it was when the axis had another name)
  std::string label;          // how a cell name shows a value ({} = the value)
  std::string doc;
  // Integer axes: the range checked and the cell's field it sets.
  std::int64_t min = 0, max = INT32_MAX;
  int CellConfig::*field = nullptr;
};

// In the order the docs list them.
const std::vector<ExperimentAxis>& experiment_axes();
// Null when `name` is no axis of the table (KIND.params.NAME is not in it).
const ExperimentAxis* find_axis(const std::string& name);
// "planner, perceiver, ..., training.r2r_per_path"
std::string axis_names();
// The names of the table's plugin axes (the KIND of KIND.params.NAME).
const std::vector<std::string>& plugin_axis_names();
std::string to_string(AxisHash hash);
// `label` with {} replaced by `value`.
std::string axis_value_label(const ExperimentAxis& axis, const std::string& value);

// An axis of an earlier mic under its name then ("train_r2r"): what to
// write now, as a sentence; "" for any other name.
std::string renamed_axis(const std::string& old_name);

// The top-level `training:` block: its keys are the axes training.KEY.
inline const std::string kTrainingBlock = "training";
// Its keys: "synthetic_per_path, r2r_per_path".
std::string training_block_keys();

}  // namespace mic::core
