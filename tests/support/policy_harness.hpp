// Runs a policy in tests through the core's EpisodeStepper (the loop of
// `mic run` and of the training rollouts): W is fixed by a planner that sets
// it, perception comes from a real perceiver plugin (e.g. `annotations`,
// loaded through plugin_loader.hpp with a context that grants the names) or
// from a FunctionPerceiver for hand-made scenes. No second episode loop.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mic/defaults.hpp"
#include "mic/mic.hpp"
#include "runner/episode_loop.hpp"

namespace mic::testing {

using PerceiveFn = std::function<mic::Perception(const mic::Observation&)>;

// A perceiver that reports what a test function says (for hand-made scenes).
class FunctionPerceiver : public mic::Perceiver {
 public:
  explicit FunctionPerceiver(PerceiveFn fn) : fn_(std::move(fn)) {}
  mic::Perception perceive(const mic::Observation& obs) const override { return fn_(obs); }

 private:
  PerceiveFn fn_;
};

// A planner that sets W to a fixed value (W_I stays the episode's unless `w` gives one).
class FixedInstruction : public mic::Planner {
 public:
  explicit FixedInstruction(mic::Instruction w) : w_(std::move(w)) {}
  void begin_episode(const mic::EpisodeView&, mic::Instruction& w, std::vector<mic::PromptRecord>&) override {
    const std::string high_level = w_.high_level.empty() ? w.high_level : w_.high_level;
    w = w_;
    w.high_level = high_level;
  }

 private:
  mic::Instruction w_;
};

struct EpisodeRun {
  std::vector<std::string> viewpoints;  // every viewpoint the policy stood on when it acted
  std::string end_reason;
  int predicted_obj_id = -1;
  std::string error;  // the stepper's error label, "" when none
};

// Runs `episode` with `policy` on W = `w` and `perceiver`, through
// core::run_episode. Every action must be valid and no plugin may throw (the
// test fails otherwise).
inline EpisodeRun run_episode(const mic::core::World& world, const mic::core::Episode& episode, mic::Policy& policy,
                              const mic::Instruction& w, const mic::Perceiver& perceiver, int max_actions = mic::defaults::kMaxActions,
                              mic::core::GlobalMoves moves = mic::core::GlobalMoves::kShortestPath) {
  mic::core::Agent agent;
  agent.moves = moves;
  agent.planners.push_back(std::make_shared<FixedInstruction>(w));
  agent.planner_names.push_back("fixed-w");
  agent.policy = std::shared_ptr<mic::Policy>(&policy, [](mic::Policy*) {});
  agent.policy_name = "policy";
  agent.perceiver = std::shared_ptr<const mic::Perceiver>(&perceiver, [](const mic::Perceiver*) {});
  agent.perceiver_name = "perceiver";
  const mic::core::EpisodeRecord r = mic::core::run_episode(world, episode, max_actions, agent);
  EXPECT_EQ(r.error, "") << episode.instr_id;
  EpisodeRun run;
  for (const auto& s : r.steps) run.viewpoints.push_back(s.viewpoint);
  run.end_reason = r.end_reason;
  run.predicted_obj_id = r.pred_obj_id;
  run.error = r.error;
  return run;
}

inline EpisodeRun run_episode(const mic::core::World& world, const mic::core::Episode& episode, mic::Policy& policy,
                              const mic::Instruction& w, const PerceiveFn& perceive, int max_actions = mic::defaults::kMaxActions) {
  return run_episode(world, episode, policy, w, FunctionPerceiver(perceive), max_actions);
}

}  // namespace mic::testing
