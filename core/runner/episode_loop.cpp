#include "runner/episode_loop.hpp"

#include <chrono>
#include <exception>

namespace mic::core {
using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

// Adds the time spent in `fn` to `total`.
template <class Fn>
void timed(double& total, Fn&& fn) {
  const auto t0 = Clock::now();
  struct Add {
    double& total;
    Clock::time_point t0;
    ~Add() { total += std::chrono::duration<double>(Clock::now() - t0).count(); }
  } add{total, t0};
  fn();
}

bool same(const mic::Instruction& a, const mic::Instruction& b) {
  return a.high_level == b.high_level && a.goal == b.goal && a.steps == b.steps;
}

std::string what_of(std::exception_ptr e) {
  try {
    std::rethrow_exception(e);
  } catch (const std::exception& ex) {
    return ex.what();
  } catch (...) {
    return "an exception that is not a std::exception";
  }
}

json labels_json(const std::vector<mic::ScoredLabel>& labels) {
  json out = json::array();
  for (const auto& l : labels) out.push_back({l.label, l.score});
  return out;
}
std::vector<mic::ScoredLabel> labels_from(const json& j) {
  std::vector<mic::ScoredLabel> out;
  for (const auto& l : j) out.push_back({l.at(0).get<std::string>(), l.at(1).get<double>()});
  return out;
}
json w_json(const mic::Instruction& w) {
  return {{"high_level", w.high_level}, {"goal", w.goal}, {"steps", w.steps}};
}
mic::Instruction w_from(const json& j) {
  return {j.at("high_level").get<std::string>(), j.at("goal").get<std::string>(),
          j.at("steps").get<std::vector<std::string>>()};
}

}  // namespace

EpisodeResult run_episode(const World& world, const Episode& episode, int max_actions, Agent& agent) {
  EpisodeResult r;
  r.instr_id = episode.instr_id;
  const auto start = Clock::now();
  Environment env(world, max_actions);
  env.reset(episode);
  const mic::EpisodeView view = episode.view();
  r.w.high_level = episode.instruction;
  std::string failing;  // which plugin call failed, for the message

  auto snapshot = [&r](int step) {
    if (r.w_history.empty() || !same(r.w_history.back().w, r.w)) r.w_history.push_back({step, r.w});
  };
  try {
    for (size_t i = 0; i < agent.planners.size(); ++i) {
      failing = "planner " + agent.planner_names[i] + ": begin_episode";
      timed(r.timings.planner_s, [&] { agent.planners[i]->begin_episode(view, r.w, r.prompts); });
    }
    snapshot(-1);
    failing = "policy " + agent.policy_name + ": begin_episode";
    timed(r.timings.policy_s, [&] { agent.policy->begin_episode(view, r.w); });

    while (!env.done()) {
      StepRecord s;
      mic::Observation obs;
      failing = "environment: observe";
      timed(r.timings.environment_s, [&] { obs = env.observe(); });
      s.step = obs.step;
      s.viewpoint = obs.viewpoint;
      failing = "perceiver " + agent.perceiver_name + ": perceive";
      timed(r.timings.perceiver_s, [&] { s.perception = agent.perceiver->perceive(obs); });
      for (size_t i = 0; i < agent.planners.size(); ++i) {
        failing = "planner " + agent.planner_names[i] + ": update";
        timed(r.timings.planner_s, [&] { agent.planners[i]->update(obs, s.perception, r.w, r.prompts); });
      }
      snapshot(obs.step);
      failing = "policy " + agent.policy_name + ": act";
      timed(r.timings.policy_s, [&] { s.action = agent.policy->act(obs, s.perception, r.w); });
      r.steps.push_back(s);
      std::string refused;
      failing = "environment: step";
      timed(r.timings.environment_s, [&] { refused = env.step(s.action); });
      if (!refused.empty()) {
        r.error = "invalid action from policy " + agent.policy_name + " at step " + std::to_string(obs.step) + ": " +
                  refused;
        break;
      }
    }
  } catch (...) {
    r.error = failing + " threw: " + what_of(std::current_exception());
  }
  r.trajectory = env.trajectory();
  r.pred_obj_id = r.error.empty() ? env.predicted_obj_id() : -1;
  r.actions = env.actions_taken();
  r.end_reason = r.error.empty() ? env.end_reason() : "error";
  r.timings.total_s = std::chrono::duration<double>(Clock::now() - start).count();
  return r;
}

json EpisodeResult::to_json(bool with_timings) const {
  json traj = json::array();
  for (const auto& p : trajectory) traj.push_back({p.viewpoint, p.heading, p.elevation});
  json history = json::array();
  for (const auto& h : w_history) history.push_back({{"step", h.step}, {"w", w_json(h.w)}});
  json steps_j = json::array();
  for (const auto& s : steps) {
    json toward = json::array();
    for (const auto& t : s.perception.toward_candidates) toward.push_back(labels_json(t));
    json action = s.action.kind == mic::Action::Kind::Move ? json{{"move", s.action.viewpoint}}
                                                           : json{{"stop", s.action.obj_id}};
    steps_j.push_back({{"step", s.step},
                       {"viewpoint", s.viewpoint},
                       {"room", s.perception.room},
                       {"room_score", s.perception.room_score},
                       {"objects", labels_json(s.perception.objects)},
                       {"toward_candidates", toward},
                       {"action", action}});
  }
  json prompts_j = json::array();
  for (const auto& p : prompts) {
    json pj = {{"source", p.source}, {"prompt", p.prompt}, {"completion", p.completion}};
    if (with_timings) pj["cached"] = p.cached;
    prompts_j.push_back(pj);
  }
  json out = {{"instr_id", instr_id}, {"trajectory", traj},   {"pred_obj_id", pred_obj_id},
              {"actions", actions},   {"end_reason", end_reason}, {"error", error},
              {"w", w_json(w)},       {"w_history", history}, {"steps", steps_j},
              {"prompts", prompts_j}};
  if (with_timings) {
    out["timings"] = {{"total_s", timings.total_s},
                      {"planner_s", timings.planner_s},
                      {"perceiver_s", timings.perceiver_s},
                      {"policy_s", timings.policy_s},
                      {"environment_s", timings.environment_s}};
  }
  return out;
}

EpisodeResult EpisodeResult::from_json(const json& j) {
  EpisodeResult r;
  r.instr_id = j.at("instr_id").get<std::string>();
  for (const auto& p : j.at("trajectory")) {
    r.trajectory.push_back({p.at(0).get<std::string>(), p.at(1).get<double>(), p.at(2).get<double>()});
  }
  r.pred_obj_id = j.at("pred_obj_id").get<int>();
  r.actions = j.at("actions").get<int>();
  r.end_reason = j.at("end_reason").get<std::string>();
  r.error = j.at("error").get<std::string>();
  r.w = w_from(j.at("w"));
  for (const auto& h : j.at("w_history")) r.w_history.push_back({h.at("step").get<int>(), w_from(h.at("w"))});
  for (const auto& s : j.at("steps")) {
    StepRecord st;
    st.step = s.at("step").get<int>();
    st.viewpoint = s.at("viewpoint").get<std::string>();
    st.perception.room = s.at("room").get<std::string>();
    st.perception.room_score = s.at("room_score").get<double>();
    st.perception.objects = labels_from(s.at("objects"));
    for (const auto& t : s.at("toward_candidates")) st.perception.toward_candidates.push_back(labels_from(t));
    const json& a = s.at("action");
    st.action = a.contains("move") ? mic::Action::move(a.at("move").get<std::string>())
                                   : mic::Action::stop(a.at("stop").get<int>());
    r.steps.push_back(std::move(st));
  }
  for (const auto& p : j.at("prompts")) {
    r.prompts.push_back({p.at("source").get<std::string>(), p.at("prompt").get<std::string>(),
                         p.at("completion").get<std::string>(), p.value("cached", false)});
  }
  if (j.contains("timings")) {
    const json& t = j.at("timings");
    r.timings = {t.value("total_s", 0.0), t.value("planner_s", 0.0), t.value("perceiver_s", 0.0),
                 t.value("policy_s", 0.0), t.value("environment_s", 0.0)};
  }
  return r;
}

}  // namespace mic::core
