#include "runner/run_folder.hpp"

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>

#include "mic/base/evenly_spaced.hpp"
#include "mic/base/io.hpp"
#include "runner/code_identity.hpp"
#include "runner/results_store.hpp"

namespace mic::core {

using base::read_json;
using base::write_atomic;
namespace fs = std::filesystem;
using nlohmann::json;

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

// A cell folder found under the output folder.
struct FoundFolder {
  fs::path dir;
  json config;  // its config.json
  bool finished = false;
  fs::file_time_type written;  // of its config.json
};

// The cell folders under `out` by cell key: config.json's "key", or for a
// folder written before keys, the key of the config it records.
std::map<std::string, std::vector<FoundFolder>> folders_by_key(const fs::path& out) {
  std::map<std::string, std::vector<FoundFolder>> found;
  if (!fs::is_directory(out)) return found;
  for (const auto& entry : fs::directory_iterator(out)) {
    const fs::path file = entry.path() / "config.json";
    if (!entry.is_directory() || !fs::exists(file)) continue;
    json config = json::parse(base::read_text(file), nullptr, false);
    if (config.is_discarded() || !config.is_object() || !config.contains("config")) continue;
    const std::string key = config.value("key", config_hash(without_code_identity(config["config"])));
    const bool finished = !finished_summary(entry.path()).is_null();
    found[key].push_back({entry.path(), std::move(config), finished, fs::last_write_time(file)});
  }
  for (auto& [key, list] : found)
    std::sort(list.begin(), list.end(), [](const FoundFolder& a, const FoundFolder& b) { return a.dir < b.dir; });
  return found;
}

std::string joined(const std::vector<std::string>& parts, const std::string& sep) {
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : sep) + p;
  return out;
}

// The folders of the plan's cell made by other code: listed in the plan, said
// once, and with --reuse-stale the newest finished one is the plan's folder.
void find_superseded(CellPlan& p, const std::map<std::string, std::vector<FoundFolder>>& found, const RunOptions& opt,
                     std::ostream& log) {
  auto it = found.find(p.cell->key);
  if (it == found.end()) return;
  const bool rerun = std::count(opt.rerun.begin(), opt.rerun.end(), p.cell->name) > 0;
  const bool current_finished = !finished_summary(p.dir).is_null();
  const FoundFolder* reuse = nullptr;
  std::string reuse_why;
  for (const auto& f : it->second) {
    if (f.dir.filename() == p.dir.filename()) continue;
    std::vector<std::string> changes = code_identity_changes(f.config.at("config"), p.cell->resolved);
    if (changes.empty()) changes.push_back(f.config.value("hash", "") == p.cell->hash ? "set aside by --rerun" : "recorded by another mic");
    const std::string why = joined(changes, "; ");
    p.superseded.push_back(f.dir.filename().string() + ": " + why);
    if (opt.reuse_stale && !rerun && !current_finished && f.finished && (!reuse || f.written > reuse->written)) {
      reuse = &f;
      reuse_why = why;
    }
  }
  if (reuse) {
    log << "cell " << p.cell->name << ": --reuse-stale: tabling " << reuse->dir.string() << ", results of other code ("
        << reuse_why << "); its row is marked (stale)\n";
    p.dir = reuse->dir;
    p.config = reuse->config;
    p.stale = reuse_why;
  } else if (!current_finished) {
    for (const auto& s : p.superseded)
      log << "cell " << p.cell->name << ": " << s << "; it runs again into " << p.dir.string()
          << " (the old folder is kept; --reuse-stale tables it instead)\n";
  }
}

// Renames a cell folder <folder>.superseded-N (the first N free); its new name.
fs::path set_aside(const fs::path& dir) {
  fs::path aside;
  for (int n = 1; aside.empty() || fs::exists(aside); ++n) aside = dir.string() + ".superseded-" + std::to_string(n);
  fs::rename(dir, aside);
  return aside;
}

json shard_json(const Shard& shard) {
  return shard.active() ? json{{"index", shard.index}, {"count", shard.count}} : json(nullptr);
}

}  // namespace

fs::path output_folder(const RunOptions& opt, const Experiment& ex) {
  fs::path out = !opt.out.empty() ? opt.out : fs::path("results") / folder_safe(ex.name);
  if (opt.out.empty() && opt.shard.active()) {
    out /= "shard-" + std::to_string(opt.shard.index) + "-of-" + std::to_string(opt.shard.count);
  }
  return out;
}

// The folder must hold this kind of run (same sharding), or nothing yet.
void check_manifest(const RunOptions& opt, const fs::path& out) {
  const fs::path manifest_file = out / "experiment.json";
  if (fs::exists(manifest_file)) {
    const json old = read_json(manifest_file);
    if (old.value("shard", json(nullptr)) != shard_json(opt.shard)) {
      throw std::runtime_error(out.string() + " holds the results of " +
                               (old["shard"].is_null() ? std::string("an unsharded run")
                                                       : "shard " + old["shard"]["index"].dump() + "/" +
                                                             old["shard"]["count"].dump()) +
                               "; give this run its own --out");
    }
  } else if (opt.require_resume) {
    throw std::runtime_error("--resume: " + out.string() + " holds no run to resume (no experiment.json)");
  }
}

std::vector<CellPlan> make_plans(const Experiment& ex, const World& world, const RunOptions& opt, const fs::path& out,
                                 std::ostream& log) {
  for (const auto& name : opt.rerun) {
    if (std::none_of(ex.cells.begin(), ex.cells.end(), [&](const CellConfig& c) { return c.name == name; })) {
      std::string known;
      for (const auto& c : ex.cells) known += (known.empty() ? "" : ", ") + c.name;
      throw std::runtime_error("--rerun " + name + ": no such cell in " + ex.file.string() + " (the cells: " + known + ")");
    }
  }
  const auto found = folders_by_key(out);
  std::vector<CellPlan> plans;
  std::set<std::string> clamped;
  size_t item = 0;
  for (const auto& cell : ex.cells) {
    CellPlan p;
    p.cell = &cell;
    p.episodes = select_episodes(world, ex, cell);
    if (cell.episodes.kind == EpisodeSelection::Kind::Spread && cell.episodes.count > p.episodes.size() &&
        clamped.insert(cell.split).second) {
      log << "warning: " << ex.file.string() << ": episodes: " << cell.episodes.count << ", but split " << cell.split
          << " has " << p.episodes.size() << ": all of them run\n";
    }
    for (const Episode* e : p.episodes) {
      if (opt.shard.owns(item++)) p.share.push_back(e);
    }
    p.dir = cell_folder(out, cell);
    std::vector<std::string> ids;
    for (const Episode* e : p.episodes) ids.push_back(e->instr_id);
    p.config = cell_config_json(ex, cell, ids);
    find_superseded(p, found, opt, log);
    p.stale_model = stale_model(p.dir);
    if (!p.stale_model.empty() && opt.reuse_stale) {
      log << "cell " << cell.name << ": --reuse-stale: " << p.dir.string() << " ran with a model trained by other code ("
          << p.stale_model << "); its row is marked (stale)\n";
      p.stale = (p.stale.empty() ? "" : p.stale + "; ") + "its model was trained by other code: " + p.stale_model;
    }
    plans.push_back(std::move(p));
  }
  return plans;
}

void set_aside_for_rerun(std::vector<CellPlan>& plans, const RunOptions& opt, std::ostream& log) {
  for (auto& p : plans) {
    const bool rerun = std::count(opt.rerun.begin(), opt.rerun.end(), p.cell->name) > 0;
    const bool stale_model = !p.stale_model.empty() && !opt.reuse_stale;
    if ((!rerun && !stale_model) || !fs::exists(p.dir)) continue;
    const fs::path aside = set_aside(p.dir);
    const std::string why = rerun ? "set aside by --rerun" : "ran with a model trained by other code (" + p.stale_model + ")";
    log << "cell " << p.cell->name << ": " << p.dir.filename().string() << " " << why << ": set aside as "
        << aside.filename().string() << " (kept); the cell runs anew" << (rerun ? "" : ", with its model trained anew")
        << "\n";
    p.superseded.push_back(aside.filename().string() + ": " + why);
    p.dir = p.dir.parent_path() / p.cell->folder();
    p.stale_model.clear();
  }
}

std::string stale_model(const fs::path& cell_dir) {
  const fs::path file = cell_dir / "model.json";
  if (!fs::exists(file)) return "";
  return read_json(file).value("stale", "");
}

std::string record_model(const fs::path& cell_dir, const PolicyModel& model, std::size_t logged) {
  const fs::path file = cell_dir / "model.json";
  const std::string dir = fs::absolute(model.dir).lexically_normal().string();
  if (fs::exists(file)) {
    const std::string before = read_json(file).value("dir", "");
    if (before != dir && logged > 0)
      return "its " + std::to_string(logged) + " logged episode(s) ran with the model in " + before + " (" +
             file.string() + "), this run's model is " + dir + "; `--rerun` the cell to run it anew with this model";
  }
  json record = {{"dir", dir}};
  if (!model.stale.empty()) record["stale"] = model.stale;
  write_atomic(file, record.dump(2) + "\n");
  return "";
}

void write_manifest(const Experiment& ex, const RunOptions& opt, const fs::path& out, const std::vector<CellPlan>& plans,
                    std::ostream& log) {
  json cells = json::array();
  std::set<std::string> own_folders;
  for (const auto& p : plans) {
    json share = json::array();
    for (const Episode* e : p.share) share.push_back(e->instr_id);
    cells.push_back({{"name", p.cell->name}, {"group", p.cell->group}, {"hash", p.cell->hash},
                     {"folder", p.dir.filename().string()},
                     {"episodes", p.episodes.size()}, {"shard_episodes", share},
                     {"uses_seed", p.cell->uses_seed()}, {"seeds_not_crossed", p.cell->seeds_not_crossed}});
    if (!p.stale.empty()) cells.back()["stale"] = p.stale;
    own_folders.insert(p.dir.filename().string());
    for (const auto& s : p.superseded) own_folders.insert(s.substr(0, s.find(':')));
  }
  json manifest = {{"experiment", ex.name},
                   {"file", fs::absolute(ex.file).string()},
                   {"overrides", ex.overrides},
                   {"shard", shard_json(opt.shard)},
                   {"data_root", fs::absolute(ex.data.root).lexically_normal().string()},
                   {"cells", cells}};
  manifest.update(table_options_json(ex.table));  // "intervals", "baseline": how the table is computed
  write_atomic(out / "experiment.json", manifest.dump(2) + "\n");
  size_t stale = 0;
  for (const auto& entry : fs::directory_iterator(out)) {
    if (entry.is_directory() && fs::exists(entry.path() / "config.json") &&
        !own_folders.count(entry.path().filename().string())) {
      ++stale;
    }
  }
  if (stale) log << "note: " << stale << " cell folder(s) in " << out.string()
                 << " belong to no cell of this experiment (an earlier version of it?); they are kept, not used\n";
}

// Episodes of a plan's share that its log lacks (lines that name no episode count as missing;
// a record the run would reject counts as logged: the dry run does not decode records).
size_t pending_episodes(const CellPlan& p) {
  std::vector<std::string> rejected;
  std::set<std::string> ids;
  for (auto& id : read_episode_ids(p.dir / "episodes.jsonl", false, &rejected)) ids.insert(std::move(id));
  size_t n = 0;
  for (const Episode* e : p.share) n += ids.count(e->instr_id) ? 0 : 1;
  return n;
}

// A finished cell's log is not read again, but a torn last line (a kill
// after the cell was scored, or a copy cut short) is cut off.
void repair_finished_log(const fs::path& log_file) {
  if (!fs::exists(log_file) || fs::file_size(log_file) == 0) return;
  std::ifstream in(log_file, std::ios::binary);
  in.seekg(-1, std::ios::end);
  if (in.get() != '\n') read_episode_ids(log_file, true);
}

void dry_run_report(const std::vector<CellPlan>& plans, const RunOptions& opt, std::ostream& log) {
  for (const auto& p : plans) {
    const bool finished = !opt.shard.active() && !finished_summary(p.dir).is_null();
    const size_t logged = p.share.size() - pending_episodes(p);
    log << "  " << p.cell->name << p.cell->marks() << "  " << p.cell->hash << "  " << p.share.size()
        << " episode(s)" << (finished ? ", finished" : logged ? ", " + std::to_string(logged) + " logged" : "")
        << (p.stale.empty() ? "" : ", stale (--reuse-stale)")
        << (p.stale_model.empty() || opt.reuse_stale ? "" : ", ran with a model trained by other code: runs anew")
        << (std::count(opt.rerun.begin(), opt.rerun.end(), p.cell->name) ? ", runs anew (--rerun)" : "") << "\n";
    for (const auto& s : p.superseded) log << "    superseded: " << s << "\n";
  }
}

// A finished run in a folder this process cannot write: only the table can be had.
bool read_only_finished(const std::vector<CellPlan>& plans, const RunOptions& opt, const fs::path& out) {
  if (opt.shard.active() || !fs::exists(out / "experiment.json") || ::access(out.c_str(), W_OK) == 0) return false;
  for (const auto& p : plans) {
    if (finished_summary(p.dir).is_null()) return false;
  }
  return true;
}

}  // namespace mic::core
