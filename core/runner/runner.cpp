#include "runner/runner.hpp"

#include <unistd.h>

#include <algorithm>
#include <deque>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "lm/lm_cache_merge.hpp"
#include "mic/base/io.hpp"
#include "mic/training.hpp"
#include "runner/cell_context.hpp"
#include "runner/crash_journal.hpp"
#include "runner/dry_run.hpp"
#include "runner/episode_loop.hpp"
#include "runner/experiment.hpp"
#include "runner/output_lock.hpp"
#include "runner/progress.hpp"
#include "runner/run_folder.hpp"
#include "runner/results_store.hpp"
#include "runner/table.hpp"

namespace mic::core {

using base::read_json;
using base::write_atomic;
namespace fs = std::filesystem;
using nlohmann::json;

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  Shard s;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("");
    size_t a = 0, b = 0;
    s.index = std::stoi(text.substr(0, slash), &a);
    s.count = std::stoi(text.substr(slash + 1), &b);
    if (a != slash || b != text.size() - slash - 1) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw std::invalid_argument("--shard '" + text + "': expected K/N, e.g. 2/8");
  }
  if (s.count < 1 || s.index < 1 || s.index > s.count) {
    throw std::invalid_argument("--shard '" + text + "': expected 1 <= K <= N");
  }
  return s;
}

int RunResult::exit_code() const {
  if (interrupted) return 130;
  for (const auto& c : cells) {
    if (!c.error.empty() || !c.finished) return 1;
  }
  return 0;
}

namespace {

// The cell's model when its policy is trainable (an empty folder otherwise);
// sets outcome.error and returns nullopt when the model cannot be had.
std::optional<PolicyModel> policy_model(const CellConfig& cell, const Experiment& ex, const RunOptions& opt,
                                        LanguageModelPool& lms, CellOutcome& outcome) {
  if (!cell.policy.has(mic::kTrainable)) return PolicyModel("");
  if (!opt.prepare_policy) {
    outcome.error = "policy " + cell.policy.label() + " is trainable, but this run has no way to find its model";
    return std::nullopt;
  }
  try {
    const CrashStage stage("policy " + cell.policy.label() + ": preparing its model");
    return opt.prepare_policy(cell, ex.data, lms);
  } catch (const std::exception& e) {
    outcome.error = std::string("preparing its policy's model failed: ") + e.what();
    return std::nullopt;
  }
}

// One agent per worker; false (outcome.error set) when a plugin cannot be made
// or a trainable policy holds no finished model (it would fail every episode).
bool make_agents(const CellConfig& cell, CellContext& ctx, std::vector<Agent>& agents, const std::string& model_dir,
                 CellOutcome& outcome) {
  outcome.error = missing_service(cell);
  if (!outcome.error.empty()) return false;
  try {
    std::shared_ptr<const mic::Perceiver> perceiver;
    {
      const CrashStage stage("perceiver " + cell.perceiver.label() + ": create");
      perceiver = ctx.create<mic::Perceiver>(cell.perceiver);
    }
    for (auto& a : agents) {
      for (const auto& p : cell.planners) {
        const CrashStage stage("planner " + p.label() + ": create");
        a.planners.push_back(ctx.create<mic::Planner>(p));
        a.planner_names.push_back(p.label());
      }
      const CrashStage stage("policy " + cell.policy.label() + ": create");
      a.policy = ctx.create<mic::Policy>(cell.policy);
      a.policy_name = cell.policy.label();
      a.moves = cell.policy.global_moves();
      a.seed = cell.seed;
      a.perceiver = perceiver;
      a.perceiver_name = cell.perceiver.label();
      const mic::Trainable* t = cell.policy.has(mic::kTrainable) ? a.policy->as_trainable() : nullptr;
      if (t && !t->has_model()) {
        outcome.error = "policy " + cell.policy.label() + " found no finished model in " + model_dir +
                        " (train it with `mic train`, or run without --no-train)";
        return false;
      }
    }
  } catch (const mic::InfrastructureError& e) {  // e.g. the LM cache cannot be opened: run again later
    outcome.infrastructure = e.what();
    return false;
  } catch (const std::exception& e) {
    outcome.error = e.what();
    return false;
  }
  return true;
}

// Tells a supervising `mic run` that this start made progress on what ended
// the previous one (so restarting again cannot loop).
void notify_recorded(const RunOptions& opt) {
  if (opt.crash_notify_fd >= 0) {
    [[maybe_unused]] ssize_t w = ::write(opt.crash_notify_fd, "recorded\n", 9);
  }
}

// Episodes a crash killed in an earlier run become error records (never
// rerun). After an abnormal end (opt.previous_end), a lone episode in flight
// is the one that ended the process; several are returned as suspects, to
// run one at a time first. A cell whose start ended it cannot run.
std::vector<std::string> record_journaled_crashes(const CellPlan& plan, EpisodeLog& episode_log, const RunOptions& opt,
                                                  CellOutcome& outcome, std::ostream& log) {
  CellJournal journal = take_crash_journal(plan.dir, opt.previous_end);
  std::vector<std::string> suspects;
  if (journal.in_flight.size() == 1) {
    const InFlight& f = journal.in_flight.front();
    journal.crashes.push_back({f.instr_id, "the process ended (" + opt.previous_end + ") in " + f.stage +
                                               " (the episode is not rerun)"});
  } else {
    for (const InFlight& f : journal.in_flight) suspects.push_back(f.instr_id);
  }
  for (const JournaledCrash& c : journal.crashes) {
    if (episode_log.finished().count(c.instr_id)) continue;
    for (const Episode* e : plan.share) {
      if (e->instr_id != c.instr_id) continue;
      episode_log.append(crash_record(*e, c.error));
      log << "cell " << plan.cell->name << ": episode " << c.instr_id << " " << c.error << "; recorded as its error\n";
    }
  }
  if (!suspects.empty())
    log << "cell " << plan.cell->name << ": " << suspects.size() << " episodes were in flight when the process ended ("
        << opt.previous_end << "); they run again one at a time to find the one that ended it\n";
  outcome.error = journal.start_error;
  if (!journal.crashes.empty() || !suspects.empty() || !journal.start_error.empty()) notify_recorded(opt);
  return suspects;
}

// A record whose trajectory leaves its scan's graph would fail scoring on
// every rerun: it is rejected at resume (moved aside, rerun).
RecordCheck viewpoints_known(const CellPlan& plan, const World& world) {
  auto scans = std::make_shared<std::map<std::string, std::string>>();
  for (const Episode* e : plan.episodes) (*scans)[e->instr_id] = e->scan;
  return [scans, &world](const EpisodeRecord& record) -> std::string {
    const auto it = scans->find(record.instr_id);
    if (it == scans->end() || !world.has_scan(it->second)) return "";
    const NavGraph& graph = world.scan(it->second).graph;
    for (const auto& step : record.trajectory) {
      const std::string& vp = step.viewpoint;
      if (!graph.contains(vp)) return "its trajectory's viewpoint '" + vp + "' is not in scan " + it->second;
    }
    return "";
  };
}

// What the workers of one cell share while they run its pending episodes.
struct CellRun {
  explicit CellRun(const std::vector<const Episode*>& p) : pending(p) {}
  const std::vector<const Episode*>& pending;
  std::atomic<size_t> next{0}, failed{0}, ran{0}, unfinished{0};
  std::atomic<bool> halt{false};  // a fatal or infrastructure error: start no more episodes
  std::mutex mutex;
  std::string fatal, infrastructure;
  LmUsage lm;  // of the episodes kept (guarded by mutex)
};

// Runs pending episodes [run.next, end) (end: pending.size() unless a lone
// worker runs suspects first).
void work_episodes(CellRun& run, Agent& agent, CrashSlot& slot, EpisodeLog& episode_log, const World& world,
                   int max_actions, const RunOptions& opt, Progress& progress, size_t end) {
  while (!(opt.stop && opt.stop->load()) && !run.halt && run.next.load() < end) {
    const size_t i = run.next++;
    if (i >= end) return;
    try {
      slot.begin(run.pending[i]->instr_id);
      EpisodeRecord r = run_episode(world, *run.pending[i], max_actions, agent);
      if (r.unfinished()) {
        // Not a result: a later run retries it. Stop the cell rather than
        // send every other episode to a dead server.
        ++run.unfinished;
        run.halt = true;
        std::lock_guard<std::mutex> lock(run.mutex);
        if (run.infrastructure.empty()) run.infrastructure = "episode " + r.instr_id + ": " + r.infrastructure_error;
      } else {
        episode_log.append(r);
        {
          std::lock_guard<std::mutex> lock(run.mutex);
          run.lm += r.lm;
        }
        ++run.ran;
        if (r.failed()) ++run.failed;
        progress.tick(r.failed());
      }
      slot.end();
    } catch (const std::exception& e) {
      run.halt = true;
      std::lock_guard<std::mutex> lock(run.mutex);
      if (run.fatal.empty()) run.fatal = std::string("episode ") + run.pending[i]->instr_id + ": " + e.what();
    }
  }
}

// Runs the pending episodes of one cell; returns when done or stopped.
void run_cell(const CellPlan& plan, const World& world, const Experiment& ex, const RunOptions& opt,
              PluginRegistry& registry, LanguageModelPool& lms, const fs::path& cache_root, int jobs,
              Progress& progress, CellOutcome& outcome, std::ostream& log) {
  const CellConfig& cell = *plan.cell;
  EpisodeLog episode_log(plan.dir / "episodes.jsonl", viewpoints_known(plan, world));
  for (const auto& r : episode_log.rejected()) log << "warning: " << r << "; the episode runs again\n";
  const std::vector<std::string> suspects = record_journaled_crashes(plan, episode_log, opt, outcome, log);
  if (!outcome.error.empty()) return;  // its start ended the process last time
  std::vector<const Episode*> pending;
  for (const bool suspect : {true, false}) {  // suspects first
    for (const Episode* e : plan.share) {
      const bool is_suspect = std::find(suspects.begin(), suspects.end(), e->instr_id) != suspects.end();
      if (is_suspect == suspect && !episode_log.finished().count(e->instr_id)) pending.push_back(e);
    }
  }
  const size_t serial = std::min(suspects.size(), pending.size());
  outcome.reused = plan.share.size() - pending.size();
  if (pending.empty()) {
    outcome.finished = true;
    return;
  }
  progress.set_cell(cell.name);
  // Shared per cell: context, perceiver (and lazily the selector and LM);
  // per worker: the planner chain and the policy.
  CrashSlot start(plan.dir, kStartSlot);  // a crash from here to the first episode: the cell cannot run
  start.begin("starting");
  const std::optional<PolicyModel> model = policy_model(cell, ex, opt, lms, outcome);
  if (!model) return;
  const std::string model_dir = model->dir.string();
  if (!model_dir.empty()) {
    log << "cell " << cell.name << ": policy model " << model_dir << (model->stale.empty() ? "" : " (stale)") << "\n";
    outcome.error = record_model(plan.dir, *model, episode_log.finished().size());
    if (!outcome.error.empty()) return;
  }
  CellContext ctx(cell, world, ex.data, cache_root, lms, registry, model_dir);
  // Episodes waiting on a coalescing LM use no CPU: run enough of them that
  // one batch fills while the previous one is in the model (twice the batch).
  const int in_flight = cell.any_has(mic::kNeedsLanguageModel) && lms.batching().enabled()
                            ? std::max(jobs, 2 * lms.batching().max_batch)
                            : jobs;
  const int workers = std::max(1, std::min<int>(in_flight, static_cast<int>(pending.size())));
  std::vector<Agent> agents(workers);
  if (!make_agents(cell, ctx, agents, model_dir, outcome)) return;
  start.end();

  CellRun run(pending);
  // The ETA counts from here: not the model's training or the plugins' loading above.
  struct Running {
    Progress& p;
    explicit Running(Progress& progress) : p(progress) { p.episodes_begin(); }
    ~Running() { p.episodes_end(); }
  } running(progress);
  std::deque<CrashSlot> slots;
  for (int w = 0; w < workers; ++w) slots.emplace_back(plan.dir, w);
  work_episodes(run, agents[0], slots[0], episode_log, world, cell.max_actions, opt, progress, serial);
  std::vector<std::thread> threads;
  for (int w = 1; w < workers; ++w)
    threads.emplace_back([&, w] {
      work_episodes(run, agents[w], slots[w], episode_log, world, cell.max_actions, opt, progress, pending.size());
    });
  work_episodes(run, agents[0], slots[0], episode_log, world, cell.max_actions, opt, progress, pending.size());
  for (auto& t : threads) t.join();
  outcome.ran = run.ran;
  outcome.failed = run.failed;
  outcome.unfinished = run.unfinished;
  outcome.infrastructure = run.infrastructure;
  outcome.error = run.fatal;
  outcome.lm = run.lm;
  outcome.finished = run.fatal.empty() && run.infrastructure.empty() && outcome.reused + outcome.ran == plan.share.size();
}

// A finished cell scored before per-episode scores named their scan (which
// the table's intervals resample) is scored again from its episode log: the
// same metrics, now with the scans.
void rescore_without_scans(const CellPlan& plan, const World& world, CellOutcome& outcome, std::ostream& log) {
  const json summary = finished_summary(plan.dir);
  const json& per = summary.contains("per_episode") ? summary["per_episode"] : json();
  if (!per.is_array() || per.empty() || per.front().contains("scan")) return;
  try {
    auto records = canonical_order(plan.config, read_episode_log(plan.dir / "episodes.jsonl"), plan.dir);
    finalize_cell(world, plan.config, records, plan.dir);
    log << "cell " << plan.cell->name << ": scored again (its summary.json predates per-episode scans)\n";
  } catch (const std::exception& e) {
    outcome.error = std::string("scoring failed: ") + e.what();
    outcome.finished = false;
  }
}

// One cell of the run: reused when finished, else run and, when complete, scored.
CellOutcome run_plan(const CellPlan& plan, bool done, const World& world, const Experiment& ex, const RunOptions& opt,
                     PluginRegistry& registry, LanguageModelPool& lms, const fs::path& cache_root, int jobs,
                     Progress& progress, std::ostream& log) {
  CellOutcome outcome;
  outcome.name = plan.cell->name;
  outcome.dir = plan.dir;
  outcome.episodes = plan.share.size();
  if (done) {
    outcome.reused = outcome.episodes;
    outcome.finished = true;
    rescore_without_scans(plan, world, outcome, log);
    return outcome;
  }
  if (opt.stop && opt.stop->load()) return outcome;
  fs::create_directories(plan.dir);
  if (!fs::exists(plan.dir / "config.json")) write_atomic(plan.dir / "config.json", plan.config.dump(2) + "\n");
  try {
    run_cell(plan, world, ex, opt, registry, lms, cache_root, jobs, progress, outcome, log);
  } catch (const std::exception& e) {  // e.g. its log cannot be read: the other cells still run
    outcome.error = e.what();
    outcome.finished = false;
  }
  if (!outcome.error.empty()) log << "cell " << outcome.name << ": cannot run: " << outcome.error << "\n";
  if (outcome.finished && !opt.shard.active()) {
    try {
      auto records = canonical_order(plan.config, read_episode_log(plan.dir / "episodes.jsonl"), plan.dir);
      finalize_cell(world, plan.config, records, plan.dir);
    } catch (const std::exception& e) {
      outcome.error = std::string("scoring failed: ") + e.what();
      outcome.finished = false;
    }
  }
  return outcome;
}

// Every language model the cells configure is made once (its parameters and
// files checked; GPT-2 reads its weights) and its cache file opened.
void check_language_models(const Experiment& ex, LanguageModelPool& lms) {
  std::set<std::string> seen;
  std::string problems;
  for (const auto& cell : ex.cells) {
    if (!cell.lm || !cell.calls_language_model() || !seen.insert(cell.lm->to_json().dump()).second) continue;
    try {
      lms.get(*cell.lm);
    } catch (const std::exception& e) {
      problems += std::string("\n  ") + e.what() + " (cell " + cell.name + ")";
    }
  }
  if (!problems.empty()) throw std::runtime_error("--dry-run: a language model cannot be used:" + problems);
}

void print_outcomes(const RunResult& result, const LanguageModelPool& lms, std::ostream& log) {
  size_t unfinished = 0;
  for (const auto& c : result.cells) {
    if (!c.error.empty()) log << "cell " << c.name << " FAILED: " << c.error << "\n";
    if (!c.infrastructure.empty()) {
      log << "cell " << c.name << " NOT FINISHED: " << c.infrastructure << "\n";
      unfinished += c.unfinished;
    }
    if (c.failed) log << "cell " << c.name << ": " << c.failed << " episode(s) ended in an error (see summary.json)\n";
  }
  if (unfinished)
    log << unfinished << " episode(s) stopped by an infrastructure failure (above) were not kept; fix it and run the "
           "same command again to run them\n";
  // The counts are the kept episodes' (lm_usage.hpp's one definition, as in
  // table.csv and the report); prompts sent for episodes not kept are said apart.
  log << usage_text(result.lm_usage);
  if (!result.lm_usage.empty() || result.lm.inner_requests) log << "LM cache: " << lms.cache_file().string() << "\n";
  if (result.lm.inner_requests > result.lm_usage.model.answers)
    log << "LM: " << result.lm.inner_requests - result.lm_usage.model.answers
        << " more prompt(s) went to models for episodes not kept (failed, stopped, or resumed later)\n";
  if (lms.batching().enabled()) {
    const LmBatchingStats b = lms.batching_stats();
    log << "LM batching: " << b.requests << " prompt(s) in " << b.batches << " model call(s), largest " << b.largest
        << ", " << b.model_seconds << " s in the model\n";
  }
  if (result.lm.empty)
    log << "warning: " << result.lm.empty << " empty completion(s) from a model were used but not cached\n";
}

}  // namespace

RunResult run_experiment(const RunOptions& opt, PluginRegistry& registry) {
  std::ostream& log = opt.log ? *opt.log : std::cerr;
  ExperimentOptions eo;
  eo.data_root = opt.data_root;
  eo.lm_override = opt.lm_override;
  eo.overrides = opt.overrides;
  eo.max_cells = opt.max_cells;
  eo.plugin_search_path = opt.plugin_search_path;
  const Experiment ex = load_experiment(opt.experiment, registry, eo);
  for (const auto& w : ex.warnings) log << "warning: " << w << "\n";

  RunResult result;
  result.out = output_folder(opt, ex);
  check_manifest(opt, result.out);
  const fs::path cache_root = !opt.cache_root.empty() ? opt.cache_root : default_cache_root();
  const auto world = World::load(ex.data, ex.splits(), false, {cache_root});
  std::vector<CellPlan> plans = make_plans(ex, *world, opt, result.out, log);
  const fs::path lm_cache = !opt.lm_cache.empty() ? opt.lm_cache : ex.lm_cache;
  // A shard writes its answers only to its own file and reads the shared
  // cache read-only: shards on several machines never write one SQLite file
  // (`mic merge` folds the shards' files into the shared one).
  const bool own_cache = opt.shard.active() && !opt.dry_run;
  const fs::path shared_cache = !lm_cache.empty() ? lm_cache : cache_root / "lm_cache.sqlite";
  LanguageModelPool lms(registry, ex.data, cache_root,
                        own_cache ? shard_lm_cache_file(result.out, opt.shard.index, opt.shard.count) : lm_cache,
                        opt.lm_batching, own_cache ? std::vector<fs::path>{shared_cache} : std::vector<fs::path>{});
  if (opt.dry_run) {
    dry_run_report(plans, opt, log);
    std::string problems;
    for (const std::string& p : construct_check(ex, *world, cache_root, lms, registry)) problems += "\n  " + p;
    if (!problems.empty()) throw std::runtime_error("--dry-run: cells that cannot start:" + problems);
    check_language_models(ex, lms);
    log << plans.size() << " cell(s) valid; nothing run (--dry-run)\n";
    return result;
  }
  if (read_only_finished(plans, opt, result.out)) {
    log << "note: " << result.out.string() << " is read-only and every cell is finished: the table, not written\n";
    result.table = read_matrix_table(result.out).markdown();
    return result;
  }
  const OutputLock lock(result.out);
  set_aside_for_rerun(plans, opt, log);
  write_manifest(ex, opt, result.out, plans, log);
  install_crash_handlers(opt.crash_notify_fd);
  const int jobs = opt.jobs > 0 ? opt.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  // Cells finished earlier are not looked at again; count what is left.
  std::vector<bool> done(plans.size(), false);
  size_t total_pending = 0;
  for (size_t i = 0; i < plans.size(); ++i) {
    done[i] = !opt.shard.active() && !finished_summary(plans[i].dir).is_null();
    if (done[i]) repair_finished_log(plans[i].dir / "episodes.jsonl");
    if (!done[i]) total_pending += pending_episodes(plans[i]);
  }
  log << ex.name << ": " << plans.size() << " cell(s), " << total_pending << " episode(s) to run"
      << (opt.shard.active() ? " (shard " + opt.shard.text() + ")" : "") << ", " << jobs << " job(s), output "
      << result.out.string() << "\n";
  {
    Progress progress(total_pending, log, opt.tty ? *opt.tty : stderr_is_tty());
    for (size_t i = 0; i < plans.size(); ++i) {
      result.cells.push_back(run_plan(plans[i], done[i], *world, ex, opt, registry, lms, cache_root, jobs, progress, log));
    }
  }
  result.interrupted = opt.stop && opt.stop->load();
  result.lm = lms.stats();
  for (const auto& c : result.cells) result.lm_usage += c.lm;
  print_outcomes(result, lms, log);
  bool all_finished = !result.interrupted;
  for (const auto& c : result.cells) all_finished = all_finished && c.finished;
  if (result.interrupted) {
    log << "interrupted: finished episodes are saved; run the same command again to resume\n";
  } else if (opt.shard.active()) {
    log << "shard " << opt.shard.text() << (all_finished ? " done" : " incomplete")
        << "; join the shards with `mic merge --out DIR SHARD_DIR...`\n";
  } else {
    const MatrixTable table = read_matrix_table(result.out);
    write_matrix_table(result.out, table);
    result.table = table.markdown();
  }
  return result;
}

}  // namespace mic::core
