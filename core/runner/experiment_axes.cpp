// The experiment file's axes (experiment_axes.hpp). The hash keys are those
// of config.json as results and model folders already hold them: renaming an
// axis here must not rename its key, or every such folder is keyed anew.
#include "runner/experiment_axes.hpp"

#include "mic/defaults.hpp"

namespace mic::core {

const std::vector<ExperimentAxis>& experiment_axes() {
  using K = AxisKind;
  using H = AxisHash;
  const std::string plugin_label = "the plugin's name, and its parameters that differ between the cells using it";
  static const std::vector<ExperimentAxis> axes = {
      {"planner", K::kPluginChain, "a plugin or a chain of plugins", "[hli]", H::kAlways, "planner",
       "the chain's labels joined by +", "planners run in order on W = [W_I, W_G, W_S]"},
      {"perceiver", K::kPlugin, "a plugin", "none", H::kAlways, "perceiver", plugin_label,
       "room and objects where the agent stands (ROASP)"},
      {"demo_selector", K::kPlugin, "a plugin or null", "null", H::kAlways, "demo_selector",
       plugin_label + "; no-demo_selector for null", "demonstrations for step-by-step planning (SODP)"},
      {"policy", K::kPlugin, "a plugin", "", H::kAlways, "policy", plugin_label, "acts on W and the perception"},
      {"lm", K::kPlugin, "a plugin or null", "null", H::kLanguageModelCells, "lm", plugin_label + "; no-lm for null",
       "the language model the cell's plugins prompt"},
      {"split", K::kSplit, "a split name", "", H::kAlways, "split", "{}",
       "the split evaluated (top level: split, or splits: [...] as an axis)"},
      {"seed", K::kInteger, "an integer >= 0", "0", H::kAlways, "seed", "seed{}",
       "the cell's seed (crossed only with cells whose plugins use it)", 0, INT64_MAX},
      {"max_actions", K::kInteger, "an integer >= 1", std::to_string(mic::defaults::kMaxActions), H::kAlways,
       "max_actions", "max{}", "the environment's action limit per episode (also at the top level)", 1, INT32_MAX,
       &CellConfig::max_actions},
      {"training.synthetic_per_path", K::kInteger, "an integer >= 0", "0", H::kTrainableWhenSet, "train_synthetic",
       "syn{}", "synthetic REVERIE-style episodes per training path added to a trainable policy's data", 0,
       INT32_MAX, &CellConfig::train_synthetic},
      {"training.r2r_per_path", K::kInteger, "an integer >= 0", "0", H::kTrainableWhenSet, "train_r2r", "r2r{}",
       "R2R train instructions per path added to a trainable policy's data", 0, INT32_MAX, &CellConfig::train_r2r},
      // 0 holds out nothing (a world of one scan); REVERIE train has 60
      // scans, and the training world refuses a count that leaves none.
      {"training.heldout_scans", K::kInteger, "an integer from 0 to 100", std::to_string(mic::defaults::kHeldoutScans),
       H::kTrainableWhenSet, "training.heldout_scans", "heldout{}",
       "train scans held out of a trainable policy's training, its scan-disjoint validation split train_heldout", 0,
       100, &CellConfig::heldout_scans},
  };
  return axes;
}

const ExperimentAxis* find_axis(const std::string& name) {
  for (const auto& a : experiment_axes())
    if (a.name == name) return &a;
  return nullptr;
}

std::string axis_names() {
  std::string out;
  for (const auto& a : experiment_axes()) out += (out.empty() ? "" : ", ") + a.name;
  return out;
}

const std::vector<std::string>& plugin_axis_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& a : experiment_axes())
      if (a.kind == AxisKind::kPlugin || a.kind == AxisKind::kPluginChain) out.push_back(a.name);
    return out;
  }();
  return names;
}

std::string training_block_keys() {
  std::string out;
  for (const auto& a : experiment_axes())
    if (a.name.rfind(kTrainingBlock + ".", 0) == 0) out += (out.empty() ? "" : ", ") + a.name.substr(kTrainingBlock.size() + 1);
  return out;
}

std::string to_string(AxisHash hash) {
  switch (hash) {
    case AxisHash::kAlways: return "always";
    case AxisHash::kLanguageModelCells: return "cells that call a language model";
    case AxisHash::kTrainableWhenSet: return "cells with a trainable policy, when not the default";
  }
  return "?";
}

std::string axis_value_label(const ExperimentAxis& axis, const std::string& value) {
  std::string out = axis.label;
  const auto at = out.find("{}");
  return at == std::string::npos ? out : out.replace(at, 2, value);
}

std::string renamed_axis(const std::string& old_name) {
  for (const auto& a : experiment_axes()) {
    if (a.hash_key == a.name || old_name != a.hash_key) continue;
    if (a.name.rfind(kTrainingBlock + ".", 0) != 0) return "'" + old_name + "' is now '" + a.name + "'";
    const std::string key = a.name.substr(kTrainingBlock.size() + 1);
    return "'" + old_name + "' is now '" + a.name + "' (at the top level: `" + kTrainingBlock + ": {" + key +
           ": N}`; in defaults, matrix, include and exclude: `" + a.name + ": N`)";
  }
  return "";
}

}  // namespace mic::core
