#include "world/duet_format.hpp"

#include <algorithm>

#include "mic/base/io.hpp"

namespace mic::core {

using base::InputError;
using json = nlohmann::json;

const char* to_string(PredictionFormat f) { return f == PredictionFormat::Duet ? "duet" : "leaderboard"; }

namespace {

PredictionFormat format_of(const json& item, const std::string& file, const std::string& where) {
  const bool leaderboard = item.is_object() && item.contains("predObjId");
  const bool duet = item.is_object() && item.contains("pred_objid");
  if (leaderboard && duet) throw InputError(file, where, "has both predObjId (leaderboard) and pred_objid (DUET)");
  if (!leaderboard && !duet)
    throw InputError(file, where + ".predObjId",
                     "missing; expected predObjId (leaderboard format) or pred_objid (DUET's prediction files), an "
                     "object id or null");
  return duet ? PredictionFormat::Duet : PredictionFormat::Leaderboard;
}

// One DUET entry: the steps' viewpoints in order, the object from pred_objid.
SubmissionEntry duet_entry(const json& item, const std::string& file, const std::string& where) {
  SubmissionEntry e;
  e.instr_id = submission_instr_id(item, file, where);
  const std::string instr = shown_instr_id(item);
  const auto& traj = base::require(item, "trajectory", json::value_t::array, file, where);
  for (size_t k = 0; k < traj.size(); ++k) {
    const std::string at = where + ".trajectory[" + std::to_string(k) + "]";
    if (!traj[k].is_array())
      throw InputError(file, at, "expected a list of viewpoints, one DUET action step (instr_id " + instr + "), got " +
                                     traj[k].dump().substr(0, 80));
    for (size_t j = 0; j < traj[k].size(); ++j) {
      if (!traj[k][j].is_string())
        throw InputError(file, at + "[" + std::to_string(j) + "]",
                         "expected a viewpoint id (instr_id " + instr + "), got " + traj[k][j].dump().substr(0, 80));
      e.trajectory.push_back(TrajectoryPoint{traj[k][j].get<std::string>(), 0.0, 0.0});
    }
  }
  e.pred_obj_id = submission_object_id(item.at("pred_objid"), file, where + ".pred_objid", instr);
  return e;
}

}  // namespace

Predictions read_predictions(const std::filesystem::path& file) {
  const std::string f = file.string();
  const json doc = base::read_json(file);
  const auto items = submission_items(doc, f);
  Predictions out;
  if (items.empty()) return out;
  out.format = format_of(*items.front().second, f, items.front().first);
  out.entries.reserve(items.size());
  for (const auto& [where, item] : items) {
    const PredictionFormat format = format_of(*item, f, where);
    if (format != out.format)
      throw InputError(f, where, std::string("is in the ") + to_string(format) + " format but the file's first entry is in the " +
                                     to_string(out.format) + " format");
    out.entries.push_back(format == PredictionFormat::Duet ? duet_entry(*item, f, where) : leaderboard_entry(*item, f, where));
  }
  return out;
}

json duet_metrics(const World& world, const std::string& split, const EvaluationReport& report) {
  double lengths = 0, sr = 0, osr = 0, spl = 0, rgs = 0, rgspl = 0;
  for (const auto& s : report.per_episode) {
    const Episode* e = world.find_episode(split, s.instr_id);
    const Scan& scan = world.scan(e->scan);
    double reference = 0;
    for (size_t k = 1; k < e->path.size(); ++k)
      reference += scan.paths.distance(scan.graph.index(e->path[k - 1]), scan.graph.index(e->path[k]));
    const double weight = reference / std::max({s.trajectory_length, reference, 0.01});
    lengths += s.trajectory_length;
    sr += s.success, osr += s.oracle_success, rgs += s.rgs;
    spl += s.success * weight, rgspl += s.rgs * weight;
  }
  const double n = std::max<double>(1, static_cast<double>(report.per_episode.size()));
  return {{"lengths", lengths / n}, {"sr", 100 * sr / n},   {"oracle_sr", 100 * osr / n},
          {"spl", 100 * spl / n},   {"rgs", 100 * rgs / n}, {"rgspl", 100 * rgspl / n}};
}

}  // namespace mic::core
