#include "runner/episode_loop.hpp"

#include <stdexcept>

namespace mic::core {
std::string exception_text(std::exception_ptr e) {
  try {
    std::rethrow_exception(e);
  } catch (const std::exception& ex) {
    return ex.what();
  } catch (...) {
    return "an exception that is not a std::exception";
  }
}

EpisodeStepper::EpisodeStepper(const World& world, const Episode& episode, int max_actions, Agent& agent)
    : agent_(agent), env_(world, max_actions, agent.moves), view_(episode.view(agent.seed)), start_(std::chrono::steady_clock::now()) {
  result_.instr_id = episode.instr_id;
  env_.reset(episode);
  result_.w.high_level = episode.instruction;
  for (size_t i = 0; i < agent_.planners.size(); ++i) {
    if (!guarded("planner " + agent_.planner_names[i] + ": begin_episode", result_.timings.planner_s,
                 [&] { agent_.planners[i]->begin_episode(view_, result_.w, result_.prompts); }))
      return;
  }
  snapshot(-1);
}

void EpisodeStepper::snapshot(int step) {
  result_.prompt_steps.resize(result_.prompts.size(), step);
  auto& h = result_.w_history;
  if (h.empty() || h.back().w != result_.w) h.push_back({step, result_.w});
}

bool EpisodeStepper::sense() {
  if (done()) return false;
  current_ = StepRecord{};
  if (!guarded("environment: observe", result_.timings.environment_s, [&] { observation_ = env_.observe(); }))
    return false;
  current_.step = prompt_step_ = observation_.step;
  current_.viewpoint = observation_.viewpoint;
  for (const auto& c : observation_.candidates) current_.candidates.push_back(c.viewpoint);
  if (!guarded("perceiver " + agent_.perceiver_name + ": perceive", result_.timings.perceiver_s,
               [&] { current_.perception = agent_.perceiver->perceive(observation_); }))
    return false;
  for (size_t i = 0; i < agent_.planners.size(); ++i) {
    if (!guarded("planner " + agent_.planner_names[i] + ": update", result_.timings.planner_s,
                 [&] { agent_.planners[i]->update(observation_, current_.perception, result_.w, result_.prompts); }))
      return false;
  }
  snapshot(observation_.step);
  sensed_ = true;
  return true;
}

void EpisodeStepper::apply(const mic::Action& action) {
  if (!sensed_) throw std::logic_error("EpisodeStepper::apply without a successful sense() before it");
  sensed_ = false;
  current_.action = action;
  result_.steps.push_back(current_);
  std::string refused;
  if (!guarded("environment: step", result_.timings.environment_s, [&] { refused = env_.step(action); })) return;
  if (!refused.empty())
    result_.error = "invalid action from policy " + agent_.policy_name + " at step " +
                    std::to_string(current_.step) + ": " + refused;
}

EpisodeRecord EpisodeStepper::result() const {
  EpisodeRecord r = result_;
  r.prompt_steps.resize(r.prompts.size(), prompt_step_);  // prompts of a call that threw
  r.trajectory = env_.trajectory();
  r.pred_obj_id = r.error.empty() ? env_.predicted_obj_id() : -1;
  r.actions = env_.actions_taken();
  r.end_reason = r.error.empty() ? env_.end_reason() : "error";
  r.timings.total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  return r;
}

EpisodeRecord run_episode(const World& world, const Episode& episode, int max_actions, Agent& agent) {
  EpisodeStepper stepper(world, episode, max_actions, agent);
  if (!stepper.policy_call("begin_episode", [&] { agent.policy->begin_episode(stepper.view(), stepper.instruction()); }))
    return stepper.result();
  while (stepper.sense()) {
    mic::Action action;
    if (!stepper.policy_call("act", [&] {
          action = agent.policy->act(stepper.observation(), stepper.perception(), stepper.instruction());
        }))
      break;
    stepper.apply(action);
  }
  return stepper.result();
}

}  // namespace mic::core
