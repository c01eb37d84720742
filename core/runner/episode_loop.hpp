// The episode stepper: the one place where an agent meets the environment.
// mic run (run_episode), the training rollouts (core/training) and the tests
// all step episodes through EpisodeStepper:
//
//   construct: reset -> W_I = instruction -> planners begin (W_G, W_S)
//   sense():   observe -> perceive -> planners update      (false once over)
//   the policy acts (run_episode, or a training loop choosing the action)
//   apply():   the environment steps (global moves walk the shortest path)
//   until STOP, the step limit, or a refused action / an exception.
//
// A plugin that throws, or an action the environment refuses, ends the
// episode as failed with the reason in error() ("planner gosp: update threw:
// ..."), the same labels everywhere; the result is still returned (and
// written) with what happened up to there, never dropped. A
// mic::InfrastructureError (a server down, a timeout, the LM cache unusable)
// ends it too, but as unfinished(): the runner does not write it and a later
// run retries it.
#pragma once

#include <chrono>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "lm/lm_usage.hpp"
#include "mic/mic.hpp"
#include "records/episode_record.hpp"
#include "world/environment.hpp"
#include "world/world.hpp"

namespace mic::core {

// The agent of one worker: its own planner chain and policy (stateful), and
// the cell's shared perceiver (thread-safe by contract).
// (policy may be null when a training loop chooses the actions.)
struct Agent {
  std::vector<std::shared_ptr<mic::Planner>> planners;
  std::vector<std::string> planner_names;  // parallel to planners, for error messages
  std::shared_ptr<mic::Policy> policy;
  std::string policy_name;
  std::shared_ptr<const mic::Perceiver> perceiver;
  std::string perceiver_name;
  // How the environment walks the policy's global moves (mic::kMovesOnSeenGraph).
  GlobalMoves moves = GlobalMoves::kShortestPath;
  // The cell's seed: the plugins' episode keys are made for it (mic::episode_key).
  std::uint64_t seed = 0;
};

// Steps one episode with the agent's planners and perceiver; the caller's
// policy (or training loop) chooses the actions. Never throws for a plugin
// failure (see above); the constructor throws only when the episode itself
// cannot be set up (scan not loaded). `agent` must outlive the stepper.
class EpisodeStepper {
 public:
  EpisodeStepper(const World& world, const Episode& episode, int max_actions, Agent& agent);

  // Observes, perceives and updates the planners; false when the episode is
  // over (ended or failed), in which case there is nothing to act on.
  bool sense();
  // Runs the policy's call `what` (e.g. "act") timed and labelled; false
  // (and the episode failed) when it threw.
  template <class Fn>
  bool policy_call(const char* what, Fn&& fn) {
    return guarded("policy " + agent_.policy_name + ": " + what, result_.timings.policy_s, fn);
  }
  // Applies the action chosen on the last sense(); a refused action ends the
  // episode as failed.
  void apply(const mic::Action& action);

  bool done() const { return env_.done() || !result_.error.empty(); }
  const std::string& error() const { return result_.error; }
  const mic::EpisodeView& view() const { return view_; }
  const mic::Instruction& instruction() const { return result_.w; }
  const mic::Observation& observation() const { return observation_; }
  const mic::Perception& perception() const { return current_.perception; }
  const Environment& environment() const { return env_; }
  const std::vector<mic::PromptRecord>& prompts() const { return result_.prompts; }

  // The result so far (final once done()).
  EpisodeRecord result() const;

 private:
  template <class Fn>
  bool guarded(const std::string& label, double& seconds, Fn&& fn);
  void snapshot(int step);  // also tags the prompts made since the last one with `step`

  Agent& agent_;
  Environment env_;
  mic::EpisodeView view_;
  EpisodeRecord result_;
  mic::Observation observation_;
  StepRecord current_;
  bool sensed_ = false;
  int prompt_step_ = -1;  // the step prompts are made at now
  std::chrono::steady_clock::time_point start_;
};

// Runs one episode: the stepper with the agent's policy. Throws only when the
// episode cannot be set up (scan not loaded).
EpisodeRecord run_episode(const World& world, const Episode& episode, int max_actions, Agent& agent);

// Adds the time spent in `fn` to `total`.
template <class Fn>
void timed(double& total, Fn&& fn) {
  const auto t0 = std::chrono::steady_clock::now();
  struct Add {
    double& total;
    std::chrono::steady_clock::time_point t0;
    ~Add() { total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
  } add{total, t0};
  fn();
}

std::string exception_text(std::exception_ptr e);
// The plugin call in progress on this thread, for the crash journal
// (crash_journal.hpp); null outside plugin calls.
void set_crash_stage(const char* stage);

template <class Fn>
bool EpisodeStepper::guarded(const std::string& label, double& seconds, Fn&& fn) {
  if (!result_.error.empty()) return false;
  struct Stage {
    explicit Stage(const std::string& label) { set_crash_stage(label.c_str()); }
    ~Stage() { set_crash_stage(nullptr); }
  } stage(label);
  LmUsageScope lm_scope(result_.lm);
  LmAnswerLog answers;
  struct Label {  // on every way out, the call's new prompt records
    EpisodeRecord& r;
    LmAnswerLog& log;
    std::size_t from;
    ~Label() {
      for (std::size_t k = from; k < r.prompts.size(); ++k) r.prompt_answers.push_back(log.label(r.prompts[k]));
    }
  } label_prompts{result_, answers, result_.prompts.size()};
  try {
    timed(seconds, fn);
    return true;
  } catch (const mic::InfrastructureError& e) {
    result_.error = result_.infrastructure_error = label + ": " + e.what();
    return false;
  } catch (...) {
    result_.error = label + " threw: " + exception_text(std::current_exception());
    return false;
  }
}

}  // namespace mic::core
