// MatterSim-style discrete navigation over a World, with DUET's global action
// space: a Move may name any viewpoint observed so far; the trajectory then
// records every viewpoint of the path walked there (and TL counts it): the
// shortest path in the house (GlobalMoves::kShortestPath), or, for a policy
// that declares mic::kMovesOnSeenGraph, the shortest path through viewpoints
// the agent stood on (kSeenGraph: every viewpoint of it but the last was
// stood on), as DUET's agent walks its own map.
//
// Conventions (MatterSim): heading is clockwise from +y, heading = atan2(dx, dy);
// elevation = atan2(dz, horizontal distance). The 36 views are
// 12 * elevation_level + heading_bin with levels -30, 0, +30 degrees (0, 1, 2)
// and 30-degree heading bins. A candidate's rel_heading, rel_elevation and
// distance are MatterSim's for the agent's pose, in double precision (within
// 1e-4 rad / 1e-5 m of its float32 values, mattersim.hpp), its view_index
// exactly the view DUET's features index for it (mattersim::duet_view_index). After a move the agent faces its last hop, at
// elevation 0. STOP does not count as an action (nor the walk of a Stop that
// names a viewpoint); every Move does, and at
// max_actions the episode ends with no object predicted.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "mic/defaults.hpp"
#include "mic/types.hpp"
#include "world/world.hpp"

namespace mic::core {

struct TrajectoryPoint {
  std::string viewpoint;
  double heading = 0.0;
  double elevation = 0.0;
};

// Absolute heading in [0, 2pi) and elevation of the direction a -> b.
double heading_towards(const Position& a, const Position& b);
double elevation_towards(const Position& a, const Position& b);
// An angle in (-pi, pi].
double normalize_angle(double radians);

enum class GlobalMoves { kShortestPath, kSeenGraph };

class Environment {
 public:
  explicit Environment(const World& world, int max_actions = mic::defaults::kMaxActions, GlobalMoves moves = GlobalMoves::kShortestPath);

  // Throws std::runtime_error when the episode's scan or start is not loaded.
  void reset(const Episode& episode);
  mic::Observation observe() const;
  // Applies one action. Returns an empty string when valid, else the reason
  // it was refused (the episode then ends as failed, with that reason).
  std::string step(const mic::Action& action);

  bool done() const { return done_; }
  int actions_taken() const { return actions_; }
  const std::vector<TrajectoryPoint>& trajectory() const { return trajectory_; }
  int predicted_obj_id() const { return predicted_obj_; }  // -1 unless a valid STOP grounded one
  // Why the episode ended: "stop", "max_actions", or the refusal reason; empty while running.
  const std::string& end_reason() const { return end_reason_; }
  const std::string& viewpoint() const;  // where the agent stands (after reset)

 private:
  void observe_neighbours();
  // Walks the shortest path to a viewpoint observed in this episode (or to
  // the start, when start_is_known); the reason it cannot ("" when it did).
  std::string walk_to(const std::string& viewpoint, bool start_is_known);
  std::string finish(std::string reason);
  // Viewpoints from current_ to target over the seen graph (empty: none).
  std::vector<int> seen_graph_path(int target) const;

  const World& world_;
  int max_actions_;
  GlobalMoves moves_;
  const Episode* episode_ = nullptr;
  const Scan* scan_ = nullptr;
  int current_ = -1;
  double heading_ = 0.0, elevation_ = 0.0;
  std::set<std::string> observed_;  // viewpoints seen as candidates (global action space)
  std::vector<char> stood_;         // per graph node: the agent stood there (kSeenGraph)
  std::vector<TrajectoryPoint> trajectory_;
  int actions_ = 0;
  bool done_ = false;
  int predicted_obj_ = -1;
  std::string end_reason_;
};

}  // namespace mic::core
