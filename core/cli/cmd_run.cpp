// `mic run EXPERIMENT.yaml`: runs an ablation matrix (see docs/experiments.md).
#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <functional>
#include <iostream>

#include <boost/program_options.hpp>
#include <yaml-cpp/yaml.h>

#include "cli/command.hpp"
#include "runner/runner.hpp"
#include "training/train_cell.hpp"

namespace po = boost::program_options;

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_requests[2];  // stop requests: sent to this process, passed on by the supervisor

// First Ctrl-C: finish the episodes in flight, write them, exit 130. Second:
// leave at once (finished episodes are already on disk). A signal sent to
// every process of the run (SLURM's scancel, requeue and time limit, kill
// -PGID, container runtimes) reaches the worker twice, directly and passed on
// by its supervisor (the parent, below): that is one request, so only a
// second one by the same path leaves at once.
extern "C" void on_signal(int, siginfo_t* info, void*) {
  const bool passed_on = info && info->si_pid == ::getppid();
  g_stop = true;
  if (g_requests[passed_on].fetch_add(1) > 0) std::_Exit(130);
}

pid_t g_child = 0;
// A Ctrl-C from the terminal reaches the child as well (same process group);
// a signal some process sent to the parent alone (kill PID) is passed on.
extern "C" void forward_signal(int sig, siginfo_t* info, void*) {
  if (g_child > 0 && info && (info->si_code == SI_USER || info->si_code == SI_QUEUE)) ::kill(g_child, sig);
}

// What the child wrote to the notification pipe: "crash" (a journaled
// crash), "recorded" (it reported what ended its predecessor), "exit" (it
// ended by itself). Read after the child is gone; never blocks.
std::string read_notes(int fd) {
  std::string notes;
  char buf[256];
  ssize_t n = 0;
  while ((n = ::read(fd, buf, sizeof buf)) > 0) notes.append(buf, static_cast<size_t>(n));
  return notes;
}

// Runs `child` (given the crash notification fd and how the previous child
// ended abnormally) in a child process. When a plugin's native crash kills
// it after the crash journal recorded the episode (crash_journal.hpp), a new
// child resumes: the crashed episode is logged as its error and the rest of
// the matrix runs. A child that ends without saying so (a plugin's exit() or
// os._exit(), a SIGKILL) is started again once told how it ended, so that the
// episode or cell start its journal left in flight is reported; a restart
// that finds nothing to report ends the run (it would recur).
int supervise(const std::function<int(int, const std::string&)>& child) {
  std::string previous_end;  // how the last child ended, when abnormally
  for (int starts = 1;; ++starts) {
    int pipe_fd[2];
    if (::pipe2(pipe_fd, O_CLOEXEC) != 0) return child(-1, "");
    std::cout.flush();
    const pid_t pid = ::fork();
    if (pid < 0) return child(-1, "");
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // a killed parent takes its child along
      if (::getppid() == 1) std::_Exit(137);
      ::close(pipe_fd[0]);
      int code = 1;
      try {
        code = child(pipe_fd[1], previous_end);
      } catch (const std::exception& e) {
        std::cerr << "mic run: error: " << e.what() << "\n";
      }
      std::cout.flush();
      [[maybe_unused]] ssize_t w = ::write(pipe_fd[1], "exit\n", 5);
      std::exit(code);
    }
    ::close(pipe_fd[1]);
    g_child = pid;
    struct sigaction sa {};
    sa.sa_sigaction = forward_signal;
    sa.sa_flags = SA_SIGINFO | SA_RESTART;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    ::fcntl(pipe_fd[0], F_SETFL, O_NONBLOCK);  // a grandchild may still hold the write end
    const std::string notes = read_notes(pipe_fd[0]);
    ::close(pipe_fd[0]);
    const bool exited = notes.find("exit\n") != std::string::npos;
    if (exited && WIFEXITED(status)) return WEXITSTATUS(status);
    const int sig = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    if (sig && notes.find("crash\n") != std::string::npos) {
      std::cerr << "mic run: a plugin crashed (signal " << sig << ", " << strsignal(sig)
                << "); its episode is recorded as failed; resuming the run (start " << starts + 1 << ")\n";
      previous_end.clear();
      continue;
    }
    const std::string how = sig ? "killed by signal " + std::to_string(sig) + " (" + strsignal(sig) + ")"
                                : "exit status " + std::to_string(WEXITSTATUS(status));
    if (!previous_end.empty() && notes.find("recorded\n") == std::string::npos) {
      std::cerr << "mic run: the run process ended (" << how << ") again, outside any episode or cell start; "
                << "finished episodes are saved\n";
      return sig ? 128 + sig : 1;
    }
    std::cerr << "mic run: the run process ended unexpectedly (" << how << "), not by mic (a plugin's exit(), "
              << "os._exit() or a kill?); the episode or cell start in flight is recorded as failed; resuming the "
              << "run (start " << starts + 1 << ")\n";
    previous_end = how;
  }
}

int run_in_process(mic::core::RunOptions& o, const po::variables_map& vm, const mic::cli::CellLocations& where,
                   int jobs);

int run_run(const std::vector<std::string>& args) {
  std::string experiment, out, shard, lm;
  std::vector<std::string> overrides;
  mic::cli::CellLocations where;
  int jobs = 0, lm_batch = 1;
  std::size_t max_cells = 10000;
  double lm_window_ms = 5.0;
  mic::core::RunOptions o;
  po::options_description opts(
      "mic run EXPERIMENT.yaml [KEY=VALUE ...] [options]\n\n"
      "Expands the experiment's matrix into cells, validates every plugin and parameter,\n"
      "then runs each cell's episodes on a thread pool and writes, per cell, the official\n"
      "submission, per-episode records and metrics, and the matrix table (table.md, table.csv).\n"
      "Finished episodes are kept: running the same command again resumes where it stopped,\n"
      "and a finished cell is never recomputed. Ctrl-C stops after the episodes in flight.\n"
      "A trainable policy (e.g. `learned`) uses its cell's model from the model cache,\n"
      "trained first (as `mic train` would) when it is missing.\n"
      "KEY=VALUE overrides a key of the file, validated as the file is (VALUE is YAML):\n"
      "episodes=200, defaults.policy.params.object_names=none, matrix.seed=[0,1];\n"
      "the run's experiment.json records them.\n\n"
      "options");
  opts.add_options()("help,h", "this text")
      ("experiment", po::value(&experiment), "the experiment YAML file")
      ("override", po::value(&overrides), "KEY=VALUE: overrides a key of the file (positional, after the file)")
      ("jobs,j", po::value(&jobs)->default_value(0), "worker threads (0: one per hardware thread); results do not depend on it")
      ("out,o", po::value(&out), "output folder (default: results/<experiment name>, shards: .../shard-K-of-N)")
      ("resume", "require that the output folder holds this experiment already (resuming is otherwise automatic)")
      ("dry-run", "validate the file and the data, list the cells and what is left to run; run nothing")
      ("shard", po::value(&shard), "K/N: run only the K-th of N slices of the (cell, episode) list; join with `mic merge`")
      ("lm", po::value(&lm), "replace the file's defaults.lm, e.g. '{name: gpt2, params: {model_dir: /models/gpt2-xl}}'")
      ("lm-batch", po::value(&lm_batch)->default_value(1),
       "coalesce up to N prompts of concurrent episodes into one model call (1: off); cells with a language "
       "model then run max(--jobs, 2N) episodes at once (one batch fills while the other is in the model). Completions are the same as one at a time")
      ("lm-batch-window-ms", po::value(&lm_window_ms)->default_value(5.0),
       "with --lm-batch: how long the oldest waiting prompt waits for batch-mates")
      ("reuse-stale", "table the results of a cell made by other code (a plugin's library, Python module or model file changed) instead of running it again; its row is marked (stale)")
      ("rerun", po::value(&o.rerun)->multitoken(), "CELL...: run these cells anew (their folders are set aside as <folder>.superseded-N, kept)")
      ("max-cells", po::value(&max_cells)->default_value(10000),
       "refuse a matrix of more cells than this (before expanding it; about 10 KB a cell)")
      ("no-train", "do not train a missing model of a trainable policy (e.g. `learned`): its cell is not run (a finished model loads)");
  mic::cli::add_cell_location_options(opts, where);
  po::positional_options_description positional;
  positional.add("experiment", 1).add("override", -1);
  po::variables_map vm;
  mic::cli::refuse_heldout_scans_option("run", args);
  if (!mic::cli::parse_options(args, opts, positional, vm)) return 0;  // --help was printed
  if (experiment.empty()) {
    std::cerr << "mic run: an experiment file is required (see mic run --help; ready ones are in configs/)\n";
    return 2;
  }
  if (!mic::cli::check_overrides("run", overrides)) return 2;
  o.experiment = experiment;
  o.overrides = overrides;
  o.out = out;
  o.jobs = jobs;
  o.require_resume = vm.count("resume") > 0;
  o.dry_run = vm.count("dry-run") > 0;
  o.reuse_stale = vm.count("reuse-stale") > 0;
  try {  // a bad command line exits 2 (docs/experiments.md)
    if (!shard.empty()) o.shard = mic::core::parse_shard(shard);
  } catch (const std::invalid_argument& e) {
    std::cerr << "mic run: " << e.what() << "\n";
    return 2;
  }
  try {
    if (!lm.empty()) YAML::Load(lm);
  } catch (const YAML::Exception& e) {
    std::cerr << "mic run: --lm is not YAML: " << e.what() << "\n";
    return 2;
  }
  if (jobs < 0) {
    std::cerr << "mic run: --jobs must be 0 (one per hardware thread) or more, got " << jobs << "\n";
    return 2;
  }
  o.data_root = where.data;
  o.lm_override = lm;
  o.max_cells = max_cells;
  o.cache_root = where.cache_dir;
  o.lm_cache = where.lm_cache;
  o.lm_batching = {lm_batch, lm_window_ms};
  if (lm_batch < 1 || !(lm_window_ms >= 0)) {
    std::cerr << "mic run: --lm-batch must be 1 or more and --lm-batch-window-ms 0 or more\n";
    return 2;
  }
  o.stop = &g_stop;

  struct sigaction sa {};
  sa.sa_sigaction = on_signal;
  sa.sa_flags = SA_SIGINFO;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  auto run = [&](int crash_notify_fd, const std::string& previous_end) {
    o.crash_notify_fd = crash_notify_fd;
    o.previous_end = previous_end;
    return run_in_process(o, vm, where, jobs);
  };
  return o.dry_run ? run(-1, "") : supervise(run);
}

int run_in_process(mic::core::RunOptions& o, const po::variables_map& vm, const mic::cli::CellLocations& where,
                   int jobs) {
  mic::core::PluginRegistry registry;
  if (!o.dry_run) {
    // A trainable policy runs with its cell's model from the model cache,
    // trained first (as `mic train` would) when missing or unfinished, unless
    // --no-train; a finished model is only loaded.
    mic::cli::quiet_openmp_workers();
    mic::core::TrainCellOptions t;
    t.train = !vm.count("no-train");
    t.reuse_stale = o.reuse_stale;
    t.cache_root = where.cache_dir;  // empty: the default
    t.threads = jobs > 0 ? jobs : 2;
    o.prepare_policy = mic::core::model_preparer(registry, t);
  }
  const mic::core::RunResult result = mic::core::run_experiment(o, registry);
  if (!result.table.empty()) std::cout << result.table;
  return result.exit_code();
}

}  // namespace
MIC_COMMAND("run", "run an experiment matrix (YAML): episodes, submissions, metrics, table", run_run);
