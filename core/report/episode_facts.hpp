// What happened in one episode, worked out from its record and the world:
// the official scores, where each step decided on the walked trajectory,
// the goal viewpoints, and one outcome (a failure category, or solved).
#pragma once

#include <set>
#include <string>
#include <vector>

#include "records/episode_record.hpp"
#include "world/world.hpp"

namespace mic::core::report {

// Decided in this order (the first that holds):
//   PluginError      the episode failed (a plugin threw, or an action was refused)
//   Solved           stopped where the target is visible and grounded it
//   WrongObject      stopped where the target is visible, grounded another object (or none)
//   WalkedOn         stood on (or walked through) a viewpoint that sees the target, ended elsewhere
//   OutOfActions     never where the target is visible; the action budget ended it
//   StoppedElsewhere stopped by itself; a viewpoint that sees the target was one hop from its path
//   NeverSaw         stopped by itself; no viewpoint that sees the target was on or next to its path
enum class Outcome { Solved, PluginError, WrongObject, WalkedOn, OutOfActions, StoppedElsewhere, NeverSaw };
inline constexpr Outcome kOutcomes[] = {Outcome::Solved,       Outcome::PluginError,      Outcome::WrongObject,
                                        Outcome::WalkedOn,     Outcome::OutOfActions,     Outcome::StoppedElsewhere,
                                        Outcome::NeverSaw};
const char* outcome_key(Outcome o);    // "solved", "plugin_error", ...
const char* outcome_label(Outcome o);  // "saw it but walked on", ...
const char* outcome_color(Outcome o);  // a CSS colour for charts

struct EpisodeFacts {
  std::string instr_id, scan;
  Outcome outcome = Outcome::NeverSaw;
  bool success = false, oracle_success = false, rgs = false;
  double spl = 0, trajectory_length = 0;
  double goal_distance = 0;  // shortest path start -> goal, metres (what SPL divides by)
  // Per step record: the index into the trajectory where that step decided.
  std::vector<int> decision_index;
  std::set<std::string> goal_viewpoints;  // viewpoints from which the target is visible
  int target_obj_id = -1;
  std::string target_name, grounded_name;  // annotated names ("" when unknown)
};

// Throws std::runtime_error when the record's viewpoints are not in the
// episode's scan (a record of another data root).
EpisodeFacts episode_facts(const World& world, const Episode& episode, const EpisodeRecord& result);

}  // namespace mic::core::report
