#include "records/episode_record.hpp"

namespace mic::core {
using nlohmann::json;

namespace {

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
// W as stored with results: the fields, and W_G / W_S as the model saw them.
json w_json(const mic::Instruction& w) {
  json steps = json::array();
  for (const auto& s : w.steps) steps.push_back({{"text", s.text}, {"origin", s.origin}});
  return {{"high_level", w.high_level},
          {"goal", {{"object", w.goal.object}, {"room", w.goal.room}, {"landmarks", w.goal.landmarks},
                    {"source", w.goal.source}}},
          {"steps", steps},
          {"rendered", {{"goal", mic::render_goal(w.goal)}, {"steps", mic::rendered_steps(w)}}}};
}
mic::Instruction w_from(const json& j) {
  mic::Instruction w;
  w.high_level = j.at("high_level").get<std::string>();
  const json& g = j.at("goal");
  w.goal = {g.at("object").get<std::string>(), g.at("room").get<std::string>(),
            g.at("landmarks").get<std::vector<std::string>>(), g.at("source").get<std::string>()};
  for (const auto& s : j.at("steps")) w.steps.push_back({s.at("text").get<std::string>(), s.at("origin").get<std::string>()});
  return w;
}

}  // namespace

EpisodeTimings& EpisodeTimings::operator+=(const EpisodeTimings& o) {
  total_s += o.total_s;
  planner_s += o.planner_s;
  perceiver_s += o.perceiver_s;
  policy_s += o.policy_s;
  environment_s += o.environment_s;
  return *this;
}

json EpisodeTimings::to_json() const {
  return {{"total_s", total_s}, {"planner_s", planner_s}, {"perceiver_s", perceiver_s}, {"policy_s", policy_s},
          {"environment_s", environment_s}};
}

json EpisodeRecord::to_json(bool with_timings) const {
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
    if (s.action.kind == mic::Action::Kind::Stop && !s.action.viewpoint.empty()) action["at"] = s.action.viewpoint;
    steps_j.push_back({{"step", s.step},
                       {"viewpoint", s.viewpoint},
                       {"candidates", s.candidates},
                       {"room", s.perception.room},
                       {"room_score", s.perception.room_score},
                       {"objects", labels_json(s.perception.objects)},
                       {"toward_candidates", toward},
                       {"action", action}});
  }
  json prompts_j = json::array();
  for (size_t k = 0; k < prompts.size(); ++k) {
    const auto& p = prompts[k];
    json pj = {{"source", p.source},
               {"prompt", p.prompt},
               {"completion", p.completion},
               {"prompt_tokens", p.prompt_tokens},
               {"completion_tokens", p.completion_tokens}};
    if (k < prompt_steps.size()) pj["step"] = prompt_steps[k];
    if (with_timings) {
      if (k < prompt_answers.size()) pj["answered_by"] = prompt_answers[k];
      pj["cached"] = p.cached;
      pj["cost"] = p.cost;
      pj["seconds"] = p.seconds;
    }
    prompts_j.push_back(pj);
  }
  json out = {{"instr_id", instr_id}, {"trajectory", traj},   {"pred_obj_id", pred_obj_id},
              {"actions", actions},   {"end_reason", end_reason}, {"error", error},
              {"w", w_json(w)},       {"w_history", history}, {"steps", steps_j},
              {"prompts", prompts_j}};
  if (with_timings) {
    out["timings"] = timings.to_json();
    out["lm"] = lm.to_json();
  }
  return out;
}

EpisodeRecord EpisodeRecord::from_json(const json& j) {
  EpisodeRecord r;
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
    if (s.contains("candidates")) st.candidates = s.at("candidates").get<std::vector<std::string>>();
    st.perception.room = s.at("room").get<std::string>();
    st.perception.room_score = s.at("room_score").get<double>();
    st.perception.objects = labels_from(s.at("objects"));
    for (const auto& t : s.at("toward_candidates")) st.perception.toward_candidates.push_back(labels_from(t));
    const json& a = s.at("action");
    st.action = a.contains("move") ? mic::Action::move(a.at("move").get<std::string>())
                                   : mic::Action::stop_at(a.value("at", std::string()), a.at("stop").get<int>());
    r.steps.push_back(std::move(st));
  }
  for (const auto& p : j.at("prompts")) {
    // Records from before token accounting have no counts: unknown.
    r.prompts.push_back({p.at("source").get<std::string>(), p.at("prompt").get<std::string>(),
                         p.at("completion").get<std::string>(), p.value("cached", false),
                         p.value("prompt_tokens", mic::kUnknownTokens), p.value("completion_tokens", mic::kUnknownTokens),
                         p.value("cost", mic::kUnpriced), p.value("seconds", 0.0)});
    // Older records have no steps; a record has them for all its prompts or none.
    if (p.contains("step")) r.prompt_steps.push_back(p.at("step").get<int>());
    if (p.contains("answered_by")) r.prompt_answers.push_back(p.at("answered_by").get<std::string>());
  }
  if (r.prompt_steps.size() != r.prompts.size()) r.prompt_steps.clear();
  if (r.prompt_answers.size() != r.prompts.size()) r.prompt_answers.clear();
  r.lm = LmUsage::of_record(j);
  r.has_timings = j.contains("timings");
  if (r.has_timings) {
    const json& t = j.at("timings");
    r.timings = {t.value("total_s", 0.0), t.value("planner_s", 0.0), t.value("perceiver_s", 0.0),
                 t.value("policy_s", 0.0), t.value("environment_s", 0.0)};
  }
  return r;
}

}  // namespace mic::core
