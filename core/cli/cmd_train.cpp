// `mic train EXPERIMENT.yaml`: trains the learned policy of every cell of an
// experiment file (the format `mic run` reads) on REVERIE train, one model per
// planner setting, and scores the selected model on val_seen.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <set>

#include <boost/program_options.hpp>

#include "cli/command.hpp"
#include "runner/experiment.hpp"
#include "training/train_cell.hpp"

namespace po = boost::program_options;

namespace {

int run_train(const std::vector<std::string>& args) {
  std::string experiment, out, device, only_cell;
  std::vector<std::string> overrides;
  mic::cli::CellLocations where;
  int threads = 2;
  po::options_description opts(
      "mic train EXPERIMENT.yaml [KEY=VALUE ...] [options]\n\n"
      "Trains the policy of each cell whose policy is trainable (e.g. `learned`) by imitation on\n"
      "REVERIE train with the cell's own planner chain and perceiver, validating each epoch on\n"
      "val_seen and on a scan-disjoint slice of train. Checkpoints go to a folder named by the hash\n"
      "of what shapes the model; running the command again resumes an interrupted training and\n"
      "skips finished ones. `mic run` finds each cell's model there by itself. The file's\n"
      "training.heldout_scans says how many train scans that slice holds (an axis, as in `mic run`).\n"
      "KEY=VALUE overrides a key of the file as in `mic run` (e.g. defaults.policy.params.rounds=2).\n\n"
      "options");
  opts.add_options()("help,h", "this text")
      ("experiment", po::value(&experiment), "the experiment YAML file (configs/train_*.yaml)")
      ("override", po::value(&overrides), "KEY=VALUE: overrides a key of the file (positional, after the file)")
      ("cell", po::value(&only_cell), "train only the cell of this name")
      ("out,o", po::value(&out), "model folder (one cell only; default: <cache-dir>/models/<policy>-<hash>, where `mic run` looks)")
      ("device", po::value(&device)->default_value("auto"), "cpu, cuda, or auto (CUDA when libtorch sees one)")
      ("threads", po::value(&threads)->default_value(2), "CPU threads for libtorch")
      ("no-eval", "skip scoring the selected model on val_seen through the episode loop");
  mic::cli::add_cell_location_options(opts, where);
  po::positional_options_description positional;
  positional.add("experiment", 1).add("override", -1);
  po::variables_map vm;
  mic::cli::refuse_heldout_scans_option("train", args);
  if (!mic::cli::parse_options(args, opts, positional, vm)) return 0;  // --help was printed
  if (experiment.empty()) {
    std::cerr << "mic train: an experiment file is required (see mic train --help; ready ones are configs/train_*.yaml)\n";
    return 2;
  }
  if (!mic::cli::check_overrides("train", overrides)) return 2;
  if (threads < 1) throw std::invalid_argument("--threads must be at least 1");
  mic::cli::quiet_openmp_workers();

  mic::core::PluginRegistry registry;
  mic::core::ExperimentOptions eo;
  eo.data_root = where.data;
  eo.overrides = overrides;
  const mic::core::Experiment ex = mic::core::load_experiment(experiment, registry, eo);
  std::vector<const mic::core::CellConfig*> cells;
  for (const auto& c : ex.cells)
    if (only_cell.empty() || c.name == only_cell) cells.push_back(&c);
  if (cells.empty()) {
    std::string names;
    for (const auto& c : ex.cells) names += (names.empty() ? "" : ", ") + c.name;
    throw std::invalid_argument(experiment + ": no cell named '" + only_cell + "' (cells: " + names + ")");
  }
  if (!out.empty() && cells.size() > 1)
    throw std::invalid_argument("--out names one folder but " + experiment + " has " + std::to_string(cells.size()) +
                                " cells; pick one with --cell");

  mic::core::TrainCellOptions o;
  o.out = out;
  o.cache_root = where.cache_dir.empty() ? mic::core::default_cache_root() : std::filesystem::path(where.cache_dir);
  o.device = device;
  o.threads = threads;
  o.evaluate = vm.count("no-eval") == 0;
  const auto world = mic::core::World::load(ex.data, {"train", "val_seen"}, false, {o.cache_root});
  mic::core::LanguageModelPool lms(registry, ex.data, o.cache_root, !where.lm_cache.empty() ? std::filesystem::path(where.lm_cache) : ex.lm_cache);

  std::set<std::string> trained;  // cells differing only in their evaluation split share a model
  std::vector<std::pair<std::string, mic::core::TrainCellResult>> results;
  for (const auto* cell : cells) {
    if (!trained.insert(mic::core::training_hash(*cell)).second) continue;
    try {
      // Rows carry what the cell reads, as `mic run`'s tables do.
      const std::string label = cell->marks().empty() ? cell->name : cell->name + " " + cell->marks();
      results.emplace_back(label, mic::core::train_cell(*cell, ex.data, world, registry, lms, o));
    } catch (const mic::core::NotTrainableError& e) {
      if (!only_cell.empty()) throw;
      std::cerr << "mic train: skipping: " << e.what() << "\n";
    }
  }
  if (results.empty()) throw std::runtime_error(experiment + ": no cell has a trainable policy");
  std::cout << "| cell | model folder | minutes | TL | OSR | SR | SPL | RGS | RGSPL |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, r] : results) {
    const auto& m = r.val_seen;
    char row[256];
    if (r.evaluated)
      std::snprintf(row, sizeof row, "%.1f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f", r.minutes, m.tl, 100 * m.osr,
                    100 * m.sr, 100 * m.spl, 100 * m.rgs, 100 * m.rgspl);
    else
      std::snprintf(row, sizeof row, "%.1f | - | - | - | - | - | -", r.minutes);
    std::cout << "| " << name << " | " << r.dir.string() << " | " << row << " |\n";
  }
  return 0;
}

}  // namespace
MIC_COMMAND("train", "train a learned policy per cell of an experiment (imitation on REVERIE train)", run_train);
