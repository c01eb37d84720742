#include "runner/results_store.hpp"

#include "mic/base/io.hpp"
#include "mic/base/metrics_json.hpp"
#include "world/evaluation.hpp"

namespace mic::core {

using base::InputError;
using base::read_json;
using base::read_text;
using base::write_atomic;
namespace fs = std::filesystem;
using nlohmann::json;

json cell_config_json(const Experiment& ex, const CellConfig& cell, const std::vector<std::string>& episode_ids) {
  return {{"experiment", ex.name},
          {"name", cell.name},
          {"group", cell.group},
          {"marks", cell.marks()},
          {"hash", cell.hash},
          {"key", cell.key},
          {"config", cell.resolved},
          {"episode_ids", episode_ids}};
}

fs::path cell_folder(const fs::path& out, const CellConfig& cell) {
  if (fs::is_directory(out)) {
    const std::string suffix = "-" + cell.hash;
    for (const auto& entry : fs::directory_iterator(out)) {
      const std::string n = entry.path().filename().string();
      if (entry.is_directory() && n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0) {
        return entry.path();
      }
    }
  }
  return out / cell.folder();
}

std::vector<EpisodeRecord> canonical_order(const json& config, std::vector<EpisodeRecord> records, const fs::path& dir) {
  std::map<std::string, EpisodeRecord> by_id;
  for (auto& r : records) {
    std::string id = r.instr_id;
    by_id.emplace(std::move(id), std::move(r));
  }
  std::vector<EpisodeRecord> out;
  std::vector<std::string> missing;
  for (const auto& id : config.at("episode_ids")) {
    auto it = by_id.find(id.get<std::string>());
    if (it == by_id.end()) {
      missing.push_back(id.get<std::string>());
    } else {
      out.push_back(std::move(it->second));
    }
  }
  if (!missing.empty()) {
    throw std::runtime_error(dir.string() + ": " + std::to_string(missing.size()) + " episode(s) not finished, e.g. " +
                             missing.front());
  }
  return out;
}

json finalize_cell(const World& world, const json& config, const std::vector<EpisodeRecord>& records, const fs::path& dir) {
  const std::string split = config.at("config").at("split").get<std::string>();
  std::vector<SubmissionEntry> entries;
  json failures = json::array();
  EpisodeTimings time;
  size_t prompts = 0;
  LmUsage lm;
  for (const auto& r : records) {
    entries.push_back({r.instr_id, r.trajectory, r.pred_obj_id});
    if (r.failed()) failures.push_back({{"instr_id", r.instr_id}, {"error", r.error}});
    time += r.timings;
    prompts += r.prompts.size();
    lm += r.lm;
  }
  write_atomic(dir / "submission.json", submission_to_json(entries).dump(2) + "\n");
  json summary = {{"name", config.at("name")},     {"group", config.at("group")},
                  {"marks", config.at("marks")},   {"hash", config.at("hash")},
                  {"split", split},                {"episodes", records.size()},
                  {"failed_episodes", failures.size()}, {"failures", failures},
                  {"prompts", prompts},            {"time", time.to_json()},
                  {"lm", lm.to_json()}};
  const auto& all = world.episodes(split);
  if (!all.empty() && !all.front().has_goal()) {
    // No ground truth (test): the submission is the result; metrics.json says why there are none.
    summary["metrics"] = nullptr;
    summary["note"] = "split " + split + " has no ground truth: submit submission.json to the REVERIE leaderboard";
    write_atomic(dir / "metrics.json", json{{"scored", false}, {"note", summary["note"]}}.dump(2) + "\n");
    write_atomic(dir / "summary.json", summary.dump(2) + "\n");
    return summary;
  }

  // Score the episodes the cell ran: the whole split, or a world holding just
  // the cell's subset (the official checks then apply to that subset).
  EvaluationReport report;
  if (entries.size() == all.size()) {
    report = evaluate(world, split, entries);
  } else {
    std::vector<Episode> subset;
    for (const auto& e : entries) {
      const Episode* ep = world.find_episode(split, e.instr_id);
      if (!ep) throw std::runtime_error(dir.string() + ": episode " + e.instr_id + " is not in split " + split);
      subset.push_back(*ep);
    }
    World sub(world.scans(), {{split, std::move(subset)}}, world.objects());
    report = evaluate(sub, split, entries);
  }
  const json metrics = base::percent_metrics_json(report.metrics);
  write_atomic(dir / "metrics.json", metrics.dump(2) + "\n");
  summary["metrics"] = metrics;
  summary["warnings"] = report.warnings;
  summary["per_episode"] = per_episode_to_json(report.per_episode);
  write_atomic(dir / "summary.json", summary.dump(2) + "\n");
  return summary;
}

json finished_summary(const fs::path& dir) {
  for (const char* f : {"config.json", "submission.json", "metrics.json", "summary.json"}) {
    if (!fs::exists(dir / f)) return nullptr;
  }
  json config = read_json(dir / "config.json");
  json summary = read_json(dir / "summary.json");
  if (summary.value("episodes", size_t{0}) != config.at("episode_ids").size()) return nullptr;
  return summary;
}

}  // namespace mic::core
