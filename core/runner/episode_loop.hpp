// The episode loop: the one place where an agent meets the environment.
// Every run (mic run, tests, benchmarks) goes through run_episode():
//
//   reset -> W_I = instruction -> planners begin (W_G, W_S) -> policy begins
//   each step: observe -> perceive -> planners update -> policy acts -> step
//   until STOP, the step limit, or a refused action / an exception.
//
// A plugin that throws, or an action the environment refuses, ends the
// episode as failed with the reason in EpisodeResult::error; the result is
// still returned (and written) with what happened up to there, never dropped.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mic/mic.hpp"
#include "world/environment.hpp"
#include "world/world.hpp"

namespace mic::core {

// The agent of one worker: its own planner chain and policy (stateful), and
// the cell's shared perceiver (thread-safe by contract).
struct Agent {
  std::vector<std::shared_ptr<mic::Planner>> planners;
  std::vector<std::string> planner_names;  // parallel to planners, for error messages
  std::shared_ptr<mic::Policy> policy;
  std::string policy_name;
  std::shared_ptr<const mic::Perceiver> perceiver;
  std::string perceiver_name;
};

struct StepRecord {
  int step = 0;
  std::string viewpoint;
  mic::Perception perception;
  mic::Action action;
};

// W as it stood from a step on (recorded whenever a planner changed it).
struct InstructionSnapshot {
  int step = 0;  // -1: after begin_episode
  mic::Instruction w;
};

struct EpisodeTimings {
  double total_s = 0, planner_s = 0, perceiver_s = 0, policy_s = 0, environment_s = 0;
};

struct EpisodeResult {
  std::string instr_id;
  std::vector<TrajectoryPoint> trajectory;
  int pred_obj_id = -1;
  int actions = 0;
  std::string end_reason;  // "stop", "max_actions", or the failure
  std::string error;       // empty unless the episode failed
  mic::Instruction w;      // the final W
  std::vector<InstructionSnapshot> w_history;
  std::vector<StepRecord> steps;
  std::vector<mic::PromptRecord> prompts;
  EpisodeTimings timings;

  bool failed() const { return !error.empty(); }
  // One line of episodes.jsonl. `with_timings` false leaves out what differs
  // between identical runs (timings, cache hits), for comparisons.
  nlohmann::json to_json(bool with_timings = true) const;
  static EpisodeResult from_json(const nlohmann::json& j);  // throws nlohmann::json::exception on bad input
};

// Runs one episode. Never throws for a plugin failure (see above); throws
// only when the episode itself cannot be set up (scan not loaded).
EpisodeResult run_episode(const World& world, const Episode& episode, int max_actions, Agent& agent);

}  // namespace mic::core
