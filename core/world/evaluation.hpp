// The official REVERIE metrics (eval_release.py), and the submission format
// [{"instr_id", "trajectory": [[vp, heading, elevation], ...], "predObjId"}].
//
// Per episode, with d = shortest distance start -> last viewpoint of the
// ground-truth path and TL = sum of shortest distances between consecutive
// trajectory viewpoints (they need not be adjacent, as in the official script):
//   success  = target objId visible (non-empty visible_pos) at the final viewpoint
//   oracle   = visible at any trajectory viewpoint
//   SPL      = success * d / max(TL, d)
//   RGS      = predObjId == objId          RGSPL = RGS * d / max(TL, d)
// Under this definition even the shortest-path oracle misses a few val_seen
// episodes: some goal viewpoints do not list their object.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mic/training.hpp"
#include "world/environment.hpp"
#include "world/world.hpp"

namespace mic::core {

struct SubmissionEntry {
  std::string instr_id;
  std::vector<TrajectoryPoint> trajectory;
  int pred_obj_id = -1;
};

struct EpisodeScore {
  std::string instr_id;
  std::string scan;  // the episode's house: intervals resample whole scans (core/stats)
  double trajectory_length = 0;
  bool success = false, oracle_success = false, rgs = false;
  double spl = 0, rgspl = 0;
};

// Reads a submission file (errors name the file and entry index): a list or,
// as the official script also takes, a dict whose values are entries.
// predObjId must be present; null means no object predicted (-1).
std::vector<SubmissionEntry> read_submission(const std::filesystem::path& file);
// The pieces of reading a submission, for other formats (world/duet_format):
// its entries with their JSON paths ("$[3]"); an entry's instr_id; an object
// id (an integer below 2^31, or a string of one; null -> -1) read exactly;
// a leaderboard entry. `file` and `where` name them in errors.
std::vector<std::pair<std::string, const nlohmann::json*>> submission_items(const nlohmann::json& doc,
                                                                            const std::string& file);
std::string submission_instr_id(const nlohmann::json& item, const std::string& file, const std::string& where);
std::string shown_instr_id(const nlohmann::json& item);  // "\"a_1\"" or "7, an integer", for messages
int submission_object_id(const nlohmann::json& v, const std::string& file, const std::string& where,
                         const std::string& instr);
SubmissionEntry leaderboard_entry(const nlohmann::json& item, const std::string& file, const std::string& where);
nlohmann::json submission_to_json(const std::vector<SubmissionEntry>& entries);  // predObjId -1 -> null
// [{instr_id, scan, trajectory_length, success, oracle_success, rgs, spl, rgspl}]
nlohmann::json per_episode_to_json(const std::vector<EpisodeScore>& scores);

// Scores one episode exactly as the official script.
EpisodeScore score_episode(const World& world, const Episode& episode, const SubmissionEntry& entry);

// Means over episodes, as the official script reports them.
// (mic::NavMetrics: the one metrics type, from here to plugins and the
// table; mic/base/metrics_json.hpp declares its keys, units and scale.)
mic::NavMetrics summarize(const std::vector<EpisodeScore>& scores);

struct EvaluationReport {
  mic::NavMetrics metrics;
  std::vector<EpisodeScore> per_episode;
  std::vector<std::string> warnings;  // e.g. ids not in the split (ignored, as the official script does)
  std::size_t split_episodes = 0;     // instructions in the split (metrics.episodes of them were scored)
  bool subset = false;                // scored as a subset (evaluate's `subset`)
};

// Checks the submission against the split (missing or duplicate ids, unknown
// viewpoints, wrong start: std::runtime_error saying how many and a few of
// them) and scores it. With `subset`, the split's instructions the
// submission does not hold are not an error: exactly those it holds are
// scored (a cell run on `episodes: N`); the default is the leaderboard's
// whole-split check.
EvaluationReport evaluate(const World& world, const std::string& split, const std::vector<SubmissionEntry>& entries,
                          bool subset = false);

}  // namespace mic::core
