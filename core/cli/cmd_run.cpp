// `mic run EXPERIMENT.yaml`: runs an ablation matrix (see docs/experiments.md).
#include <csignal>
#include <iostream>

#include <boost/program_options.hpp>

#include "cli/command.hpp"
#include "runner/runner.hpp"
#include "training/train_cell.hpp"

namespace po = boost::program_options;

namespace {

std::atomic<bool> g_stop{false};

// First Ctrl-C: finish the episodes in flight, write them, exit 130. Second:
// leave at once (finished episodes are already on disk).
extern "C" void on_signal(int) {
  if (g_stop.exchange(true)) std::_Exit(130);
}

int run_run(const std::vector<std::string>& args) {
  std::string experiment, out, shard, lm;
  mic::cli::CellLocations where;
  int jobs = 0, heldout = 6;
  po::options_description opts(
      "mic run EXPERIMENT.yaml [options]\n\n"
      "Expands the experiment's matrix into cells, validates every plugin and parameter,\n"
      "then runs each cell's episodes on a thread pool and writes, per cell, the official\n"
      "submission, per-episode records and metrics, and the matrix table (table.md, table.csv).\n"
      "Finished episodes are kept: running the same command again resumes where it stopped,\n"
      "and a finished cell is never recomputed. Ctrl-C stops after the episodes in flight.\n"
      "A trainable policy (e.g. `learned`) uses its cell's model from the model cache,\n"
      "trained first (as `mic train` would) when it is missing.\n\n"
      "options");
  opts.add_options()("help,h", "this text")
      ("experiment", po::value(&experiment), "the experiment YAML file")
      ("jobs,j", po::value(&jobs)->default_value(0), "worker threads (0: one per hardware thread); results do not depend on it")
      ("out,o", po::value(&out), "output folder (default: results/<experiment name>, shards: .../shard-K-of-N)")
      ("resume", "require that the output folder holds this experiment already (resuming is otherwise automatic)")
      ("dry-run", "validate the file and the data, list the cells and what is left to run; run nothing")
      ("shard", po::value(&shard), "K/N: run only the K-th of N slices of the (cell, episode) list; join with `mic merge`")
      ("lm", po::value(&lm), "replace the file's defaults.lm, e.g. '{name: gpt2, params: {model_dir: /models/gpt2-xl}}'")
      ("no-train", "do not train a missing model of a trainable policy (e.g. `learned`): its cell is not run (a finished model loads)");
  mic::cli::add_training_options(opts, heldout);
  mic::cli::add_cell_location_options(opts, where);
  po::positional_options_description positional;
  positional.add("experiment", 1);
  po::variables_map vm;
  if (!mic::cli::parse_options(args, opts, positional, vm)) return 0;  // --help was printed
  if (experiment.empty()) {
    std::cerr << "mic run: an experiment file is required (see mic run --help; ready ones are in configs/)\n";
    return 2;
  }
  mic::core::RunOptions o;
  o.experiment = experiment;
  o.out = out;
  o.jobs = jobs;
  o.require_resume = vm.count("resume") > 0;
  o.dry_run = vm.count("dry-run") > 0;
  if (!shard.empty()) o.shard = mic::core::parse_shard(shard);
  o.data_root = where.data;
  o.lm_override = lm;
  o.cache_root = where.cache_dir;
  o.lm_cache = where.lm_cache;
  o.stop = &g_stop;

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  mic::core::PluginRegistry registry;
  if (!o.dry_run) {
    // A trainable policy runs with its cell's model from the model cache,
    // trained first (as `mic train` would) when missing or unfinished, unless
    // --no-train; a finished model is only loaded.
    mic::cli::quiet_openmp_workers();
    mic::core::TrainCellOptions t;
    t.train = !vm.count("no-train");
    t.cache_root = where.cache_dir;  // empty: the default
    t.threads = jobs > 0 ? jobs : 2;
    t.heldout_scans = heldout;
    o.prepare_policy = mic::core::model_preparer(registry, t);
  }
  const mic::core::RunResult result = mic::core::run_experiment(o, registry);
  if (!result.table.empty()) std::cout << result.table;
  return result.exit_code();
}

}  // namespace
MIC_COMMAND("run", "run an experiment matrix (YAML): episodes, submissions, metrics, table", run_run);
