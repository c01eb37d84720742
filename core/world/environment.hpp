// MatterSim-style discrete navigation over a World, with DUET's global action
// space: a Move may name any viewpoint observed so far; the trajectory then
// records every viewpoint of the shortest path there (and TL counts it).
#pragma once

#include <set>
#include <string>
#include <vector>

#include "mic/types.hpp"
#include "world/world.hpp"

namespace mic::core {

struct TrajectoryPoint {
  std::string viewpoint;
  double heading = 0.0;
  double elevation = 0.0;
};

class Environment {
 public:
  explicit Environment(const World& world, int max_actions = 15);

  void reset(const Episode& episode);
  mic::Observation observe() const;
  // Applies one action. Returns an empty string when valid, else the reason
  // it was refused (the episode then ends as failed, with that reason).
  std::string step(const mic::Action& action);

  bool done() const { return done_; }
  int actions_taken() const { return actions_; }
  const std::vector<TrajectoryPoint>& trajectory() const { return trajectory_; }
  int predicted_obj_id() const { return predicted_obj_; }  // -1 unless a valid STOP grounded one

 private:
  const World& world_;
  int max_actions_;
  const Episode* episode_ = nullptr;
  const Scan* scan_ = nullptr;
  int current_ = -1;
  double heading_ = 0.0, elevation_ = 0.0;
  std::set<std::string> observed_;  // viewpoints seen as candidates (global action space)
  std::vector<TrajectoryPoint> trajectory_;
  int actions_ = 0;
  bool done_ = false;
  int predicted_obj_ = -1;
};

}  // namespace mic::core
