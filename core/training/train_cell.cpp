#include "training/train_cell.hpp"

#include <algorithm>
#include <chrono>
#include <iostream>
#include <stdexcept>

#include "mic/base/evenly_spaced.hpp"
#include "mic/base/io.hpp"
#include "mic/base/metrics_json.hpp"
#include "mic/base/sha256.hpp"
#include "runner/code_identity.hpp"
#include "runner/experiment_axes.hpp"
#include "runner/output_lock.hpp"
#include "training/training_world.hpp"

namespace mic::core {

using base::write_atomic;
using base::sha256_hex;

namespace fs = std::filesystem;

nlohmann::json training_config(const CellConfig& cell) {
  nlohmann::json j = cell.resolved;
  j.erase("split");  // the model is trained on train whatever split the cell is evaluated on
  j.erase("episodes");
  j.erase(find_axis("training.heldout_scans")->hash_key);  // in "training" below, whatever its value
  j["training"] = {{"split", "train"}, {"heldout_scans", cell.heldout_scans}, {"validation", {"train_heldout", "val_seen"}}};
  return j;
}

std::string training_hash(const CellConfig& cell) { return sha256_hex(training_config(cell).dump()); }

fs::path default_model_dir(const CellConfig& cell, const fs::path& cache_root) {
  return cache_root / "models" / (folder_safe(cell.policy.name) + "-" + training_hash(cell).substr(0, 16));
}

namespace {
// Model folders of the cell's policy under <cache root>/models trained with
// the same config but by other code, newest first, each with what changed.
std::vector<std::pair<fs::path, std::string>> stale_models(const CellConfig& cell, const fs::path& models,
                                                           const fs::path& current) {
  std::vector<std::pair<fs::path, std::string>> out;
  if (!fs::is_directory(models)) return out;
  const nlohmann::json now = training_config(cell);
  const std::string key = config_hash(without_code_identity(now));
  const std::string prefix = folder_safe(cell.policy.name) + "-";
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(models))
    if (e.is_directory() && e.path().filename().string().rfind(prefix, 0) == 0 && e.path() != current) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end(), [](const fs::path& a, const fs::path& b) {
    return fs::last_write_time(a) > fs::last_write_time(b);
  });
  for (const auto& d : dirs) {
    if (!fs::is_regular_file(d / "config.json")) continue;
    const nlohmann::json c = nlohmann::json::parse(base::read_text(d / "config.json"), nullptr, false);
    if (c.is_discarded() || !c.contains("config") || config_hash(without_code_identity(c["config"])) != key) continue;
    std::string why;
    for (const auto& line : code_identity_changes(c["config"], now)) why += (why.empty() ? "" : "; ") + line;
    out.emplace_back(d, why.empty() ? "recorded by another mic" : why);
  }
  return out;
}

// The cell's episode selection on val_seen, as the runner selects them
// (everything when the cell is evaluated on another split).
std::vector<std::string> evaluation_ids(const CellConfig& cell, const std::vector<std::string>& all) {
  if (cell.split != "val_seen") return {};
  switch (cell.episodes.kind) {
    case EpisodeSelection::Kind::All: return {};
    case EpisodeSelection::Kind::Ids: return cell.episodes.ids;
    case EpisodeSelection::Kind::Spread: {
      std::vector<std::string> out;
      for (size_t i : base::evenly_spaced(all.size(), cell.episodes.count)) out.push_back(all[i]);
      return out;
    }
  }
  return {};
}
}  // namespace

namespace {
// Whether a model folder holds anything of a training: a folder holding only
// the lock (left by a `--no-train` run that found no model) holds none.
bool holds_a_training(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != ".lock") return true;
  return false;
}
}  // namespace

TrainCellResult train_cell(const CellConfig& cell, const DataPaths& data, std::shared_ptr<const World> world,
                           PluginRegistry& registry, LanguageModelPool& lms, const TrainCellOptions& options) {
  const auto started = std::chrono::steady_clock::now();
  const fs::path cache_root = options.cache_root.empty() ? default_cache_root() : options.cache_root;
  TrainCellResult result;
  result.dir = options.out.empty() ? default_model_dir(cell, cache_root) : options.out;
  std::ostream& log = options.log ? *options.log : std::cerr;
  if (options.out.empty() && !holds_a_training(result.dir)) {
    const auto stale = stale_models(cell, cache_root / "models", result.dir);
    if (!stale.empty() && options.reuse_stale) {
      log << "cell " << cell.name << ": --reuse-stale: its model is " << stale.front().first.string()
          << ", trained by other code (" << stale.front().second << ")\n";
      result.dir = stale.front().first;
      result.stale = stale.front().second;
    } else if (!stale.empty()) {
      log << "cell " << cell.name << ": model folder " << stale.front().first.string() << " was trained by other code ("
          << stale.front().second << "); the model is trained anew into " << result.dir.string()
          << " (the old folder is kept; --reuse-stale uses it)\n";
    }
  }

  if (!cell.policy.has(mic::kTrainable))
    throw NotTrainableError("cell " + cell.name + ": policy " + cell.policy.label() +
                            " cannot be trained (its descriptor, as configured, has no mic::kTrainable); `mic train` "
                            "trains policies such as 'learned'");
  // One trainer per model folder (two shards, two `mic train`): the second
  // waits, then finds the model finished. The lock is a flock: a killed
  // trainer's lock is gone with it.
  const OutputLock lock(result.dir, "mic training cell " + cell.name + ",", std::cerr);
  // An oracle planner writes W from ground truth in training as in scoring.
  CellContext ctx(cell, *world, data, cache_root, lms, registry, result.dir.string(), {"train", cell.split});
  std::shared_ptr<mic::Policy> policy = ctx.create<mic::Policy>(cell.policy);
  mic::Trainable* trainable = policy->as_trainable();
  if (!trainable)
    throw std::logic_error("policy " + cell.policy.name + " declares mic::kTrainable but as_trainable() is null");
  const bool finished = trainable->has_model();
  if (finished && !options.evaluate) return result;  // `mic run` only loads it
  if (!finished && !options.train)
    throw std::runtime_error("the model of cell " + cell.name + " is not trained (" + result.dir.string() +
                             "); run `mic train` on this experiment, or `mic run` without --no-train");
  std::shared_ptr<mic::Perceiver> perceiver = ctx.create<mic::Perceiver>(cell.perceiver);

  TrainingOptions o;
  o.checkpoint_dir = result.dir;
  o.config_json = training_config(cell).dump();
  o.seed = cell.seed;
  o.device = options.device;
  o.threads = options.threads;
  o.max_actions = cell.max_actions;
  o.heldout_scans = cell.heldout_scans;
  o.synthetic_per_path = cell.train_synthetic;
  if (cell.train_r2r > 0) o.r2r = load_r2r_episodes(data.get("r2r_train"), cell.train_r2r);
  for (const auto& p : cell.planners) o.planner_names.push_back(p.label());
  o.perceiver_name = cell.perceiver.label();
  o.policy_name = cell.policy.label();
  o.moves = cell.policy.global_moves();
  CellTrainingWorld training(
      world,
      [&ctx, &cell] {
        PlannerChain chain;
        for (const auto& p : cell.planners) chain.push_back(ctx.create<mic::Planner>(p));
        return chain;
      },
      perceiver, o);
  std::string held;
  for (const auto& s : training.heldout()) held += (held.empty() ? "" : " ") + s;
  auto count = [&](const char* split) { return std::to_string(training.episodes(split).size()); };
  training.log("training cell " + cell.name + " (" + count("train") + " train episodes, " + count("train_synthetic") +
               " synthetic, " + count("train_r2r") + " R2R; held out for validation: " + held + ") into " +
               result.dir.string());
  if (!finished) trainable->train(training);

  if (options.evaluate) {
    // A fresh instance loaded from the folder, as `mic run` will load it.
    std::shared_ptr<mic::Policy> reloaded = ctx.create<mic::Policy>(cell.policy);
    result.val_seen = training.evaluate(reloaded, "val_seen", evaluation_ids(cell, training.episodes("val_seen")));
    result.evaluated = true;
    const mic::NavMetrics& m = result.val_seen;
    nlohmann::json report = base::percent_metrics_json(m);
    report["episodes"] = m.episodes;
    report["cell"] = cell.name;
    write_atomic(result.dir / "val_seen_metrics.json", report.dump(2) + "\n");
  }
  result.minutes = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() / 60;
  return result;
}

std::function<PolicyModel(const CellConfig&, const DataPaths&, LanguageModelPool&)> model_preparer(
    PluginRegistry& registry, TrainCellOptions options) {
  options.evaluate = false;  // the run scores it
  auto world = std::make_shared<std::shared_ptr<const World>>();
  return [&registry, options, world](const CellConfig& cell, const DataPaths& data, LanguageModelPool& lms) {
    if (!*world) *world = World::load(data, {"train", "val_seen"}, false, {options.cache_root});
    const TrainCellResult trained = train_cell(cell, data, *world, registry, lms, options);
    return PolicyModel(trained.dir, trained.stale);
  };
}

}  // namespace mic::core
