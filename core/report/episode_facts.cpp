#include "report/episode_facts.hpp"

#include <stdexcept>

#include "world/evaluation.hpp"

namespace mic::core::report {

const char* outcome_key(Outcome o) {
  switch (o) {
    case Outcome::Solved: return "solved";
    case Outcome::PluginError: return "plugin_error";
    case Outcome::WrongObject: return "wrong_object";
    case Outcome::WalkedOn: return "walked_on";
    case Outcome::OutOfActions: return "out_of_actions";
    case Outcome::StoppedElsewhere: return "stopped_elsewhere";
    case Outcome::NeverSaw: return "never_saw";
  }
  return "?";
}

const char* outcome_label(Outcome o) {
  switch (o) {
    case Outcome::Solved: return "solved";
    case Outcome::PluginError: return "plugin error";
    case Outcome::WrongObject: return "stopped at the goal, grounded the wrong object";
    case Outcome::WalkedOn: return "saw the target but walked on";
    case Outcome::OutOfActions: return "ran out of actions";
    case Outcome::StoppedElsewhere: return "stopped elsewhere (a goal viewpoint was one hop away)";
    case Outcome::NeverSaw: return "never saw the target";
  }
  return "?";
}

const char* outcome_color(Outcome o) {
  switch (o) {
    case Outcome::Solved: return "#3a9d4a";
    case Outcome::PluginError: return "#7a1f1f";
    case Outcome::WrongObject: return "#e0a100";
    case Outcome::WalkedOn: return "#e0662b";
    case Outcome::OutOfActions: return "#8a5ab8";
    case Outcome::StoppedElsewhere: return "#4a78c2";
    case Outcome::NeverSaw: return "#9a9a9a";
  }
  return "#000";
}

namespace {

// Where each step decided: its viewpoint, searched forward on the trajectory
// (a global move appends every viewpoint of the walked path, ending at the
// next step's viewpoint, and a shortest path visits no viewpoint twice).
std::vector<int> decision_indices(const EpisodeRecord& r) {
  std::vector<int> out;
  size_t from = 0;
  for (const auto& s : r.steps) {
    size_t k = from;
    while (k < r.trajectory.size() && r.trajectory[k].viewpoint != s.viewpoint) ++k;
    if (k == r.trajectory.size()) {
      throw std::runtime_error("episode " + r.instr_id + ": step " + std::to_string(s.step) + "'s viewpoint " +
                               s.viewpoint + " is not on its trajectory after index " + std::to_string(from));
    }
    out.push_back(static_cast<int>(k));
    from = k;
  }
  return out;
}

bool next_to_goal(const NavGraph& g, const EpisodeRecord& r, const std::set<std::string>& goals) {
  for (const auto& p : r.trajectory) {
    const int i = g.index(p.viewpoint);
    for (const auto& e : g.neighbors(i)) {
      if (goals.count(g.id(e.to))) return true;
    }
  }
  return false;
}

Outcome classify(const EpisodeFacts& f, const EpisodeRecord& r, const NavGraph& g) {
  if (r.failed()) return Outcome::PluginError;
  if (f.success && r.end_reason == "stop") return f.rgs ? Outcome::Solved : Outcome::WrongObject;
  if (f.oracle_success && !f.success) return Outcome::WalkedOn;
  if (r.end_reason != "stop") return Outcome::OutOfActions;
  return next_to_goal(g, r, f.goal_viewpoints) ? Outcome::StoppedElsewhere : Outcome::NeverSaw;
}

}  // namespace

EpisodeFacts episode_facts(const World& world, const Episode& episode, const EpisodeRecord& result) {
  EpisodeFacts f;
  f.instr_id = result.instr_id;
  f.scan = episode.scan;
  f.target_obj_id = episode.obj_id;
  const Scan& scan = world.scan(episode.scan);
  for (const auto& p : result.trajectory) {
    if (!scan.graph.contains(p.viewpoint)) {
      throw std::runtime_error("episode " + result.instr_id + ": viewpoint " + p.viewpoint + " is not in scan " +
                               episode.scan + " (results of another data root?)");
    }
  }
  f.decision_index = decision_indices(result);
  if (episode.has_goal()) {
    for (const auto& vp : world.objects().viewpoints_seeing(episode.scan, episode.obj_id)) f.goal_viewpoints.insert(vp);
    const EpisodeScore score = score_episode(world, episode, {result.instr_id, result.trajectory, result.pred_obj_id});
    f.success = score.success;
    f.oracle_success = score.oracle_success;
    f.rgs = score.rgs;
    f.spl = score.spl;
    f.trajectory_length = score.trajectory_length;
    f.goal_distance = scan.paths.distance(scan.graph.index(episode.path.front()), scan.graph.index(episode.path.back()));
    if (!f.goal_viewpoints.empty()) f.target_name = world.objects().name(episode.scan, *f.goal_viewpoints.begin(), episode.obj_id);
  }
  if (result.pred_obj_id >= 0) {
    for (const auto& vp : world.objects().viewpoints_seeing(episode.scan, result.pred_obj_id)) {
      f.grounded_name = world.objects().name(episode.scan, vp, result.pred_obj_id);
      break;
    }
  }
  f.outcome = classify(f, result, scan.graph);
  return f;
}

}  // namespace mic::core::report
