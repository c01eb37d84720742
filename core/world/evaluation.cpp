#include "world/evaluation.hpp"

#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "mic/base/io.hpp"

namespace mic::core {

using base::InputError;
using base::read_json;
using base::require;

using json = nlohmann::json;

namespace {
// "N ids: a, b, c, ..." with at most `shown` of them.
std::string some_of(const std::vector<std::string>& items, size_t shown = 5) {
  std::string out;
  for (size_t i = 0; i < items.size() && i < shown; ++i) out += (i ? ", " : "") + items[i];
  if (items.size() > shown) out += ", ...";
  return out;
}

}  // namespace

// Object ids are parsed exactly: a value that does not fit an int (REVERIE's
// ids are small) is refused, never truncated into another object's id.
int submission_object_id(const json& v, const std::string& file, const std::string& where, const std::string& instr) {
  if (v.is_null()) return -1;
  const std::string of = " (instr_id " + instr + ")";
  if (v.is_number_integer()) {
    if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(INT_MAX))
      throw InputError(file, where, v.dump() + " is not an object id" + of + ": object ids are below 2^31");
    const std::int64_t id = v.get<std::int64_t>();
    if (id > INT_MAX) throw InputError(file, where, v.dump() + " is not an object id" + of + ": object ids are below 2^31");
    return id < 0 ? -1 : static_cast<int>(id);
  }
  if (v.is_string()) {  // some agents write the id as a string; the official comparison is on str()
    const std::string s = v.get<std::string>();
    int id = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), id);
    if (!s.empty() && s.find_first_not_of("0123456789") == std::string::npos) {
      if (ec == std::errc() && end == s.data() + s.size()) return id;
      throw InputError(file, where, "\"" + s + "\" is not an object id" + of + ": object ids are below 2^31");
    }
  }
  throw InputError(file, where, "expected an object id (an integer) or null" + of + ", got " + v.dump().substr(0, 40));
}

namespace {
double ratio_or_one(double d, double length) {
  // d / max(TL, d); the official script would divide by zero when both are 0.
  const double denom = std::max(length, d);
  return denom > 0 ? d / denom : 1.0;
}
}  // namespace

std::vector<std::pair<std::string, const json*>> submission_items(const json& doc, const std::string& file) {
  // The official script takes a list, or a dict whose values are entries.
  std::vector<std::pair<std::string, const json*>> items;
  if (doc.is_array()) {
    for (size_t i = 0; i < doc.size(); ++i) items.emplace_back("$[" + std::to_string(i) + "]", &doc[i]);
  } else if (doc.is_object()) {
    for (const auto& [k, v] : doc.items()) items.emplace_back("$." + k, &v);
  } else {
    throw InputError(file, "$", "expected a list of {instr_id, trajectory, predObjId}");
  }
  return items;
}

std::string submission_instr_id(const json& item, const std::string& file, const std::string& where) {
  const auto& id = item.is_object() ? item.find("instr_id") : item.end();
  if (!item.is_object() || id == item.end() || !(id->is_string() || id->is_number_integer()))
    throw InputError(file, where + ".instr_id", "expected an instruction id \"{path_id}_{objId}_{k}\"");
  return id->is_string() ? id->get<std::string>() : id->dump();
}

std::string shown_instr_id(const json& item) {
  const json& id = item.at("instr_id");
  return id.is_string() ? id.dump() : id.dump() + ", an integer";
}

SubmissionEntry leaderboard_entry(const json& item, const std::string& f, const std::string& where) {
  SubmissionEntry e;
  e.instr_id = submission_instr_id(item, f, where);
  const std::string instr = shown_instr_id(item);
  const auto& traj = require(item, "trajectory", json::value_t::array, f, where);
  for (size_t k = 0; k < traj.size(); ++k) {
    const std::string at = where + ".trajectory[" + std::to_string(k) + "]";
    const auto& p = traj[k];
    if (!p.is_array() || p.size() != 3 || !p[0].is_string())
      throw InputError(f, at, "expected [viewpoint, heading, elevation] (instr_id " + instr + "), got " +
                                  p.dump().substr(0, 80));
    TrajectoryPoint tp;
    tp.viewpoint = p[0].get<std::string>();
    if (!p[1].is_number()) throw InputError(f, at + "[1]", "expected a heading in radians");
    if (!p[2].is_number()) throw InputError(f, at + "[2]", "expected an elevation in radians");
    tp.heading = p[1].get<double>();
    tp.elevation = p[2].get<double>();
    e.trajectory.push_back(std::move(tp));
  }
  auto pred = item.find("predObjId");
  if (pred == item.end()) throw InputError(f, where + ".predObjId", "missing; expected an object id or null");
  e.pred_obj_id = submission_object_id(*pred, f, where + ".predObjId", instr);
  return e;
}

std::vector<SubmissionEntry> read_submission(const std::filesystem::path& file) {
  const json doc = read_json(file);
  std::vector<SubmissionEntry> out;
  for (const auto& [where, item] : submission_items(doc, file.string()))
    out.push_back(leaderboard_entry(*item, file.string(), where));
  return out;
}

json per_episode_to_json(const std::vector<EpisodeScore>& scores) {
  json out = json::array();
  for (const auto& s : scores)
    out.push_back({{"instr_id", s.instr_id}, {"scan", s.scan}, {"trajectory_length", s.trajectory_length}, {"success", s.success},
                   {"oracle_success", s.oracle_success}, {"rgs", s.rgs}, {"spl", s.spl}, {"rgspl", s.rgspl}});
  return out;
}

json submission_to_json(const std::vector<SubmissionEntry>& entries) {
  json out = json::array();
  for (const auto& e : entries) {
    json traj = json::array();
    for (const auto& p : e.trajectory) traj.push_back(json::array({p.viewpoint, p.heading, p.elevation}));
    out.push_back({{"instr_id", e.instr_id}, {"trajectory", std::move(traj)},
                   {"predObjId", e.pred_obj_id >= 0 ? json(e.pred_obj_id) : json(nullptr)}});
  }
  return out;
}

EpisodeScore score_episode(const World& world, const Episode& episode, const SubmissionEntry& entry) {
  if (!episode.has_goal()) throw std::runtime_error(episode.instr_id + ": the episode has no ground truth (test split)");
  if (entry.trajectory.empty()) throw std::runtime_error(episode.instr_id + ": empty trajectory");
  const Scan& scan = world.scan(episode.scan);
  const ObjectIndex& objects = world.objects();
  std::vector<int> nodes;
  nodes.reserve(entry.trajectory.size());
  for (const auto& p : entry.trajectory) {
    int i = scan.graph.index(p.viewpoint);
    if (i < 0) throw std::runtime_error(episode.instr_id + ": viewpoint " + p.viewpoint + " is not in scan " + episode.scan);
    nodes.push_back(i);
  }
  const int start = scan.graph.index(episode.path.front()), goal = scan.graph.index(episode.path.back());
  if (nodes.front() != start)
    throw std::runtime_error(episode.instr_id + ": the trajectory starts at " + entry.trajectory.front().viewpoint +
                             ", not at the episode's start " + episode.path.front());

  EpisodeScore s;
  s.instr_id = episode.instr_id;
  s.scan = episode.scan;
  // As eval_release.py: consecutive points need not be adjacent; each hop
  // counts its shortest-path distance (0 for a repeated viewpoint).
  for (size_t k = 1; k < nodes.size(); ++k) {
    const double d = scan.paths.distance(nodes[k - 1], nodes[k]);
    if (!std::isfinite(d))
      throw std::runtime_error(episode.instr_id + ": no path from " + entry.trajectory[k - 1].viewpoint + " to " +
                               entry.trajectory[k].viewpoint + " in scan " + episode.scan);
    s.trajectory_length += d;
  }
  s.success = objects.is_visible(episode.scan, entry.trajectory.back().viewpoint, episode.obj_id);
  for (const auto& p : entry.trajectory)
    if (objects.is_visible(episode.scan, p.viewpoint, episode.obj_id)) {
      s.oracle_success = true;
      break;
    }
  s.rgs = entry.pred_obj_id >= 0 && entry.pred_obj_id == episode.obj_id;
  const double d = scan.paths.distance(start, goal);
  if (!std::isfinite(d)) throw std::runtime_error(episode.instr_id + ": the goal cannot be reached from the start");
  const double weight = ratio_or_one(d, s.trajectory_length);
  s.spl = s.success ? weight : 0.0;
  s.rgspl = s.rgs ? weight : 0.0;
  return s;
}

mic::NavMetrics summarize(const std::vector<EpisodeScore>& scores) {
  mic::NavMetrics m;
  m.episodes = scores.size();
  for (const auto& s : scores) {
    m.tl += s.trajectory_length;
    m.osr += s.oracle_success;
    m.sr += s.success;
    m.spl += s.spl;
    m.rgs += s.rgs;
    m.rgspl += s.rgspl;
  }
  if (m.episodes > 0)
    for (double* v : {&m.tl, &m.osr, &m.sr, &m.spl, &m.rgs, &m.rgspl}) *v /= static_cast<double>(m.episodes);
  return m;
}

EvaluationReport evaluate(const World& world, const std::string& split, const std::vector<SubmissionEntry>& entries,
                          bool subset) {
  const auto& all = world.episodes(split);
  if (!all.empty() && !all.front().has_goal())
    throw std::runtime_error("split " + split + " has no ground truth (test is scored by the REVERIE leaderboard)");
  EvaluationReport report;
  report.split_episodes = all.size();
  report.subset = subset;
  std::unordered_map<std::string, const SubmissionEntry*> by_id;
  std::vector<std::string> duplicates, unknown, missing, bad;
  for (const auto& e : entries) {
    if (!world.find_episode(split, e.instr_id)) {
      unknown.push_back(e.instr_id);
      continue;
    }
    if (!by_id.emplace(e.instr_id, &e).second) duplicates.push_back(e.instr_id);
  }
  std::vector<const Episode*> episodes;  // scored, in split order
  for (const auto& ep : all) {
    if (by_id.count(ep.instr_id)) episodes.push_back(&ep);
    else if (!subset) missing.push_back(ep.instr_id);
  }
  if (subset && episodes.empty())
    throw std::runtime_error("invalid submission: none of its " + std::to_string(entries.size()) +
                             " instruction id(s) is in " + split);
  if (!unknown.empty())
    report.warnings.push_back(std::to_string(unknown.size()) + " instruction id(s) not in " + split +
                              " were ignored (as the official script does): " + some_of(unknown));

  std::ostringstream problems;
  if (!missing.empty())
    problems << "\n  missing " << missing.size() << " of " << all.size() << " instruction ids of " << split << ": "
             << some_of(missing) << " (a submission of a subset scores with --subset)";
  if (!duplicates.empty())
    problems << "\n  " << duplicates.size() << " duplicate instruction id(s): " << some_of(duplicates);
  if (!missing.empty() || !duplicates.empty()) throw std::runtime_error("invalid submission:" + problems.str());

  report.per_episode.reserve(episodes.size());
  for (const Episode* ep : episodes) {
    try {
      report.per_episode.push_back(score_episode(world, *ep, *by_id.at(ep->instr_id)));
    } catch (const std::runtime_error& err) {
      bad.push_back(err.what());
    }
  }
  if (!bad.empty()) {
    std::string msg = "invalid submission: " + std::to_string(bad.size()) + " trajectory error(s):";
    for (size_t i = 0; i < bad.size() && i < 5; ++i) msg += "\n  " + bad[i];
    if (bad.size() > 5) msg += "\n  ...";
    throw std::runtime_error(msg);
  }

  // The official RGS compares ids only; say so when a prediction is not even
  // visible where the agent stopped (an agent run by mic cannot do this).
  std::vector<std::string> unseen;
  for (const Episode* ep : episodes) {
    const SubmissionEntry& e = *by_id.at(ep->instr_id);
    if (e.pred_obj_id >= 0 && !world.objects().is_visible(ep->scan, e.trajectory.back().viewpoint, e.pred_obj_id))
      unseen.push_back(ep->instr_id);
  }
  if (!unseen.empty())
    report.warnings.push_back(std::to_string(unseen.size()) +
                              " prediction(s) name an object not visible at the final viewpoint (RGS compares ids only, "
                              "as the official definition does): " + some_of(unseen));

  report.metrics = summarize(report.per_episode);
  return report;
}

}  // namespace mic::core
