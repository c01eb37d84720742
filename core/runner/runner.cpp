#include "runner/runner.hpp"

#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "mic/base/evenly_spaced.hpp"
#include "mic/base/io.hpp"
#include "runner/cell_context.hpp"
#include "runner/episode_loop.hpp"
#include "runner/experiment.hpp"
#include "runner/progress.hpp"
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

// The episodes a cell runs, in the split's order.
std::vector<const Episode*> select_episodes(const World& world, const Experiment& ex, const CellConfig& cell) {
  const auto& all = world.episodes(cell.split);
  std::vector<const Episode*> out;
  const EpisodeSelection& sel = cell.episodes;
  switch (sel.kind) {
    case EpisodeSelection::Kind::All:
      for (const auto& e : all) out.push_back(&e);
      break;
    case EpisodeSelection::Kind::Spread: {
      // N evenly spaced over the file: every house of the split is sampled,
      // where the first N would be a few houses only.
      for (size_t i : base::evenly_spaced(all.size(), sel.count)) out.push_back(&all[i]);
      break;
    }
    case EpisodeSelection::Kind::Ids: {
      std::vector<std::string> missing;
      for (const auto& id : sel.ids) {
        const Episode* e = world.find_episode(cell.split, id);
        if (e) {
          out.push_back(e);
        } else {
          missing.push_back(id);
        }
      }
      if (!missing.empty()) {
        throw ConfigError(ex.file.string(), sel.mark,
                          "episodes: " + std::to_string(missing.size()) + " id(s) not in split " + cell.split +
                              ", e.g. '" + missing.front() + "' (ids are instr_id values {path_id}_{objId}_{k})");
      }
      break;
    }
  }
  if (out.empty()) throw ConfigError(ex.file.string(), sel.mark, "split " + cell.split + " has no episodes");
  return out;
}

struct CellPlan {
  const CellConfig* cell = nullptr;
  std::vector<const Episode*> episodes;  // the whole cell, canonical order
  std::vector<const Episode*> share;     // this shard's slice
  fs::path dir;
  json config;
};

// Runs the pending episodes of one cell; returns when done or stopped.
void run_cell(const CellPlan& plan, const World& world, const Experiment& ex, const RunOptions& opt,
              PluginRegistry& registry, LanguageModelPool& lms, const fs::path& cache_root, int jobs,
              Progress& progress, CellOutcome& outcome, std::ostream& log) {
  const CellConfig& cell = *plan.cell;
  EpisodeLog episode_log(plan.dir / "episodes.jsonl");
  std::vector<const Episode*> pending;
  for (const Episode* e : plan.share) {
    if (!episode_log.finished().count(e->instr_id)) pending.push_back(e);
  }
  outcome.reused = plan.share.size() - pending.size();
  if (pending.empty()) {
    outcome.finished = true;
    return;
  }
  progress.set_cell(cell.name);

  // Shared per cell: context, perceiver (and lazily the selector and LM);
  // per worker: the planner chain and the policy.
  // A trainable policy (capability kTrainable, as configured) gets its cell's
  // model folder from the hook (trained first when missing and allowed).
  std::string model_dir;
  if (cell.policy.has(mic::kTrainable)) {
    if (!opt.prepare_policy) {
      outcome.error = "policy " + cell.policy.label() + " is trainable, but this run has no way to find its model";
      log << "cell " << cell.name << ": cannot start: " << outcome.error << "\n";
      return;
    }
    try {
      model_dir = opt.prepare_policy(cell, ex.data, lms).string();
      log << "cell " << cell.name << ": policy model " << model_dir << "\n";
    } catch (const std::exception& e) {
      outcome.error = std::string("preparing its policy's model failed: ") + e.what();
      log << "cell " << cell.name << ": cannot start: " << outcome.error << "\n";
      return;
    }
  }
  CellContext ctx(cell, world, ex.data, cache_root, lms, registry, model_dir);
  const int workers = std::max(1, std::min<int>(jobs, static_cast<int>(pending.size())));
  std::vector<Agent> agents(workers);
  try {
    std::shared_ptr<const mic::Perceiver> perceiver = ctx.create<mic::Perceiver>(cell.perceiver);
    for (auto& a : agents) {
      for (const auto& p : cell.planners) {
        a.planners.push_back(ctx.create<mic::Planner>(p));
        a.planner_names.push_back(p.label());
      }
      a.policy = ctx.create<mic::Policy>(cell.policy);
      a.policy_name = cell.policy.label();
      a.perceiver = perceiver;
      a.perceiver_name = cell.perceiver.label();
    }
  } catch (const std::exception& e) {
    outcome.error = e.what();
    log << "cell " << cell.name << ": cannot start: " << e.what() << "\n";
    return;
  }

  std::atomic<size_t> next{0};
  std::atomic<size_t> failed{0}, ran{0};
  std::mutex error_mutex;
  std::string fatal;  // an error that stops the cell (the log cannot be written, ...)
  auto work = [&](Agent& agent) {
    while (true) {
      if (opt.stop && opt.stop->load()) return;
      {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!fatal.empty()) return;
      }
      const size_t i = next++;
      if (i >= pending.size()) return;
      try {
        EpisodeResult r = run_episode(world, *pending[i], cell.max_actions, agent);
        episode_log.append(r.to_json());
        ++ran;
        if (r.failed()) ++failed;
        progress.tick(r.failed());
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (fatal.empty()) fatal = std::string("episode ") + pending[i]->instr_id + ": " + e.what();
      }
    }
  };
  std::vector<std::thread> threads;
  for (int w = 1; w < workers; ++w) threads.emplace_back(work, std::ref(agents[w]));
  work(agents[0]);
  for (auto& t : threads) t.join();
  outcome.ran = ran;
  outcome.failed = failed;
  outcome.error = fatal;
  outcome.finished = fatal.empty() && outcome.reused + outcome.ran == plan.share.size();
}

}  // namespace

RunResult run_experiment(const RunOptions& opt, PluginRegistry& registry) {
  std::ostream& log = opt.log ? *opt.log : std::cerr;
  ExperimentOptions eo;
  eo.data_root = opt.data_root;
  eo.lm_override = opt.lm_override;
  eo.plugin_search_path = opt.plugin_search_path;
  const Experiment ex = load_experiment(opt.experiment, registry, eo);
  for (const auto& w : ex.warnings) log << "warning: " << w << "\n";

  RunResult result;
  result.out = !opt.out.empty() ? opt.out : fs::path("results") / folder_safe(ex.name);
  if (opt.out.empty() && opt.shard.active()) {
    result.out /= "shard-" + std::to_string(opt.shard.index) + "-of-" + std::to_string(opt.shard.count);
  }
  const fs::path manifest_file = result.out / "experiment.json";
  const json shard_json =
      opt.shard.active() ? json{{"index", opt.shard.index}, {"count", opt.shard.count}} : json(nullptr);
  if (fs::exists(manifest_file)) {
    const json old = read_json(manifest_file);
    if (old.value("shard", json(nullptr)) != shard_json) {
      throw std::runtime_error(result.out.string() + " holds the results of " +
                               (old["shard"].is_null() ? std::string("an unsharded run")
                                                       : "shard " + old["shard"]["index"].dump() + "/" +
                                                             old["shard"]["count"].dump()) +
                               "; give this run its own --out");
    }
  } else if (opt.require_resume) {
    throw std::runtime_error("--resume: " + result.out.string() + " holds no run to resume (no experiment.json)");
  }

  const auto world = World::load(ex.data, ex.splits());
  std::vector<CellPlan> plans;
  size_t item = 0;
  json manifest_cells = json::array();
  std::set<std::string> own_folders;
  for (const auto& cell : ex.cells) {
    CellPlan p;
    p.cell = &cell;
    p.episodes = select_episodes(*world, ex, cell);
    for (const Episode* e : p.episodes) {
      if (opt.shard.owns(item++)) p.share.push_back(e);
    }
    p.dir = cell_folder(result.out, cell);
    std::vector<std::string> ids;
    for (const Episode* e : p.episodes) ids.push_back(e->instr_id);
    p.config = cell_config_json(ex, cell, ids);
    json share = json::array();
    for (const Episode* e : p.share) share.push_back(e->instr_id);
    manifest_cells.push_back({{"name", cell.name}, {"hash", cell.hash}, {"folder", p.dir.filename().string()},
                              {"episodes", p.episodes.size()}, {"shard_episodes", share}});
    own_folders.insert(p.dir.filename().string());
    plans.push_back(std::move(p));
  }

  if (opt.dry_run) {
    for (const auto& p : plans) {
      const bool finished = !opt.shard.active() && !finished_summary(p.dir).is_null();
      const size_t logged = read_episode_log(p.dir / "episodes.jsonl").size();
      log << "  " << p.cell->name << p.cell->marks() << "  " << p.cell->hash << "  " << p.share.size()
          << " episode(s)" << (finished ? ", finished" : logged ? ", " + std::to_string(logged) + " logged" : "") << "\n";
    }
    log << plans.size() << " cell(s) valid; nothing run (--dry-run)\n";
    return result;
  }
  fs::create_directories(result.out);
  write_atomic(manifest_file, json{{"experiment", ex.name},
                                   {"file", fs::absolute(ex.file).string()},
                                   {"shard", shard_json},
                                   {"data_root", fs::absolute(ex.data.root).lexically_normal().string()},
                                   {"cells", manifest_cells}}
                                      .dump(2) + "\n");
  size_t stale = 0;
  for (const auto& entry : fs::directory_iterator(result.out)) {
    if (entry.is_directory() && fs::exists(entry.path() / "config.json") &&
        !own_folders.count(entry.path().filename().string())) {
      ++stale;
    }
  }
  if (stale) log << "note: " << stale << " cell folder(s) in " << result.out.string()
                 << " belong to no cell of this experiment (an earlier version of it?); they are kept, not used\n";

  const fs::path cache_root = !opt.cache_root.empty() ? opt.cache_root : default_cache_root();
  const fs::path lm_cache = !opt.lm_cache.empty() ? opt.lm_cache : ex.lm_cache;
  LanguageModelPool lms(registry, ex.data, cache_root, lm_cache);
  const int jobs = opt.jobs > 0 ? opt.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));

  // Cells finished earlier are not looked at again; count what is left.
  std::vector<bool> done(plans.size(), false);
  size_t total_pending = 0;
  for (size_t i = 0; i < plans.size(); ++i) {
    if (!opt.shard.active() && !finished_summary(plans[i].dir).is_null()) {
      done[i] = true;
      continue;
    }
    const auto logged = read_episode_log(plans[i].dir / "episodes.jsonl");
    std::set<std::string> ids;
    for (const auto& r : logged) ids.insert(r["instr_id"].get<std::string>());
    for (const Episode* e : plans[i].share) total_pending += ids.count(e->instr_id) ? 0 : 1;
  }
  log << ex.name << ": " << plans.size() << " cell(s), " << total_pending << " episode(s) to run"
      << (opt.shard.active() ? " (shard " + opt.shard.text() + ")" : "") << ", " << jobs << " job(s), output "
      << result.out.string() << "\n";

  {
    Progress progress(total_pending, log, opt.tty ? *opt.tty : stderr_is_tty());
    for (size_t i = 0; i < plans.size(); ++i) {
      CellOutcome outcome;
      outcome.name = plans[i].cell->name;
      outcome.dir = plans[i].dir;
      outcome.episodes = plans[i].share.size();
      if (done[i]) {
        outcome.reused = outcome.episodes;
        outcome.finished = true;
        result.cells.push_back(outcome);
        continue;
      }
      if (opt.stop && opt.stop->load()) {
        result.cells.push_back(outcome);
        continue;
      }
      fs::create_directories(plans[i].dir);
      if (!fs::exists(plans[i].dir / "config.json")) {
        write_atomic(plans[i].dir / "config.json", plans[i].config.dump(2) + "\n");
      }
      run_cell(plans[i], *world, ex, opt, registry, lms, cache_root, jobs, progress, outcome, log);
      if (outcome.finished && !opt.shard.active()) {
        try {
          auto records = canonical_order(plans[i].config, read_episode_log(plans[i].dir / "episodes.jsonl"),
                                         plans[i].dir);
          finalize_cell(*world, plans[i].config, records, plans[i].dir);
        } catch (const std::exception& e) {
          outcome.error = std::string("scoring failed: ") + e.what();
          outcome.finished = false;
        }
      }
      result.cells.push_back(outcome);
    }
  }
  result.interrupted = opt.stop && opt.stop->load();
  result.lm = lms.stats();

  for (const auto& c : result.cells) {
    if (!c.error.empty()) log << "cell " << c.name << " FAILED: " << c.error << "\n";
    if (c.failed) log << "cell " << c.name << ": " << c.failed << " episode(s) ended in an error (see summary.json)\n";
  }
  log << "LM: " << result.lm.inner_requests << " prompt(s) sent to models, " << result.lm.hits
      << " answered by the cache (" << lms.cache_file().string() << ")\n";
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
