#include "report/episode_page.hpp"

#include <map>
#include <set>
#include <sstream>

#include "report/html.hpp"
#include "runner/report.hpp"

namespace mic::core::report {

using nlohmann::json;

namespace {

std::string labels_text(const std::vector<mic::ScoredLabel>& labels) {
  std::string s;
  for (const auto& l : labels) s += (s.empty() ? "" : ", ") + l.label + " " + num(l.score);
  return s;
}

// A viewpoint id (32 hex digits in Matterport3D) shortened, the whole id in its tooltip.
std::string vp_html(const std::string& vp) {
  if (vp.size() <= 10) return esc(vp);
  return "<span title='" + esc(vp) + "'>" + esc(vp.substr(0, 8)) + "…</span>";
}

std::string action_text(const mic::Action& a) {
  if (a.kind == mic::Action::Kind::Move) return "move to " + a.viewpoint;
  return a.obj_id >= 0 ? "stop, ground object " + std::to_string(a.obj_id) : "stop, no object";
}

std::string scores_line(const EpisodeFacts& f, const EpisodeRecord& r) {
  std::ostringstream s;
  s << "SR " << f.success << " · OSR " << f.oracle_success << " · RGS " << f.rgs << " · SPL " << num(f.spl) << " · TL "
    << num(f.trajectory_length) << " m · " << r.actions << " action(s), ended: " << r.end_reason;
  return s.str();
}

std::string w_history_html(const EpisodeRecord& r, const std::string& id) {
  std::ostringstream s;
  s << "<h3>W as it stood</h3><table><tr><th>from</th><th>W = [W<sub>I</sub>, W<sub>G</sub>, W<sub>S</sub>]</th></tr>";
  for (const auto& h : r.w_history) {
    s << "<tr id='" << id << "w" << h.step << "'><td>" << (h.step < 0 ? std::string("begin") : "step " + std::to_string(h.step))
      << "</td><td>" << w_html(h.w) << "</td></tr>";
  }
  s << "</table>";
  return s.str();
}

// Which of the step's candidates it moved to, and what it perceived toward each.
std::string toward_html(const StepRecord& st) {
  std::ostringstream s;
  const auto& toward = st.perception.toward_candidates;
  const size_t n = std::max(st.candidates.size(), toward.size());
  for (size_t c = 0; c < n; ++c) {
    const bool known = c < st.candidates.size();  // older records do not name the candidates
    const std::string vp = known ? st.candidates[c] : "";
    const bool chosen = known && st.action.kind == mic::Action::Kind::Move && st.action.viewpoint == vp;
    s << "<div" << (chosen ? " style='font-weight:600'" : "") << ">" << (known ? vp_html(vp) : "candidate " + std::to_string(c))
      << (chosen ? " ←" : "") << ": "
      << esc(c < toward.size() ? labels_text(toward[c]) : "") << "</div>";
  }
  return s.str();
}

std::string steps_html(const EpisodeRecord& r, const EpisodeFacts& f, const std::string& id) {
  std::map<int, std::vector<size_t>> prompts_at;
  for (size_t k = 0; k < r.prompt_steps.size(); ++k) prompts_at[r.prompt_steps[k]].push_back(k);
  std::set<int> replanned;
  for (const auto& h : r.w_history) replanned.insert(h.step);
  std::ostringstream s;
  s << "<h3>Steps</h3><table class='steps'><tr><th>step</th><th>viewpoint</th><th>perceived (room; objects)</th>"
       "<th>toward each candidate</th><th>W</th><th>prompts</th><th>action</th></tr>";
  for (size_t i = 0; i < r.steps.size(); ++i) {
    const StepRecord& st = r.steps[i];
    const int walked = (i + 1 < f.decision_index.size() ? f.decision_index[i + 1]
                                                        : static_cast<int>(r.trajectory.size()) - 1) - f.decision_index[i];
    s << "<tr><td class='n'>" << st.step << "</td><td>" << vp_html(st.viewpoint) << "</td><td>"
      << esc(st.perception.room) << (st.perception.room.empty() ? "" : " " + num(st.perception.room_score)) << "; "
      << esc(labels_text(st.perception.objects)) << "</td><td>" << toward_html(st) << "</td><td>"
      << (replanned.count(st.step) ? "<a href='#" + id + "w" + std::to_string(st.step) + "'>re-planned</a>" : "")
      << "</td><td>";
    for (size_t k : prompts_at[st.step]) s << "<a href='#" << id << "p" << k << "'>#" << k << "</a> ";
    s << "</td><td>" << (st.action.kind == mic::Action::Kind::Move ? "move to " + vp_html(st.action.viewpoint) : esc(action_text(st.action)))
      << (walked > 1 ? " <small>(global: " + std::to_string(walked) + " hops walked)</small>" : "") << "</td></tr>";
  }
  s << "</table>";
  if (r.prompt_steps.empty() && !r.prompts.empty()) s << "<p class='meta'>This record does not say at which step each prompt was made.</p>";
  return s.str();
}

// Who answered prompt k, in the words of lm/lm_usage.hpp's one definition.
std::string answered_by(const EpisodeEntry& rec, size_t k) {
  const EpisodeRecord& r = rec.record;
  if (!rec.record.has_timings) return "cache use not recorded";
  if (k < r.prompt_answers.size()) {
    const std::string& a = r.prompt_answers[k];
    if (a == "model") return "model call";
    if (a == "cache") return "answered by the cache (cost 0)";
    return "no language model (recorded by the planner)";
  }
  // Records from before the core labelled them: the cache flag alone.
  return r.prompts[k].cached ? "answered by the cache"
                             : "not answered by the cache (a model call, or no language model: this record does not say)";
}

std::string prompts_html(const EpisodeEntry& rec, const std::string& id) {
  const EpisodeRecord& r = rec.record;
  std::ostringstream s;
  s << "<h3>Prompts (" << r.prompts.size() << ")</h3>";
  for (size_t k = 0; k < r.prompts.size(); ++k) {
    const auto& p = r.prompts[k];
    s << "<div id='" << id << "p" << k << "'><b>#" << k << "</b> " << esc(p.source);
    if (k < r.prompt_steps.size()) s << " · " << (r.prompt_steps[k] < 0 ? std::string("begin") : "step " + std::to_string(r.prompt_steps[k]));
    s << " · " << answered_by(rec, k);
    if (k < rec.prompt_extras.size()) {
      for (const auto& [key, v] : rec.prompt_extras[k].items()) s << " · " << esc(key) << " " << esc(v.is_string() ? v.get<std::string>() : v.dump());
    }
    s << "<details><summary>prompt (" << p.prompt.size() << " characters)</summary><pre>" << esc(p.prompt)
      << "</pre></details><pre>" << esc(p.completion) << "</pre></div>";
  }
  return s.str();
}

std::string timings_html(const EpisodeEntry& rec) {
  if (!rec.record.has_timings) return "<p class='meta'>No timings in this record.</p>";
  const EpisodeTimings& t = rec.record.timings;
  std::ostringstream s;
  s << "<h3>Timings</h3><table><tr><th>total</th><th>planners</th><th>perceiver</th><th>policy</th><th>environment</th></tr><tr>";
  for (double v : {t.total_s, t.planner_s, t.perceiver_s, t.policy_s, t.environment_s}) s << "<td class='n'>" << num(v * 1000, 1) << " ms</td>";
  s << "</tr></table>";
  return s.str();
}

std::string grounding_caption(const EpisodeFacts& f, const EpisodeRecord& r) {
  std::string s = "grounded: " + (r.pred_obj_id >= 0 ? "object " + std::to_string(r.pred_obj_id) +
                                                           (f.grounded_name.empty() ? "" : " (" + f.grounded_name + ")")
                                                     : std::string("none"));
  s += " · target: object " + std::to_string(f.target_obj_id) + (f.target_name.empty() ? "" : " (" + f.target_name + ")");
  return s;
}

std::string panel_html(const World& world, const Episode& ep, const Floors& floors, const EpisodePanel& p, size_t n) {
  const EpisodeRecord& r = p.entry->record;
  const EpisodeFacts& f = p.facts;
  const std::string id = "c" + std::to_string(n) + "-";
  MapOverlay o;
  for (const auto& t : r.trajectory) o.trajectory.push_back(t.viewpoint);
  o.decision_index = f.decision_index;
  o.goal_viewpoints = f.goal_viewpoints;
  if (r.pred_obj_id >= 0) {
    for (const auto& vp : world.objects().viewpoints_seeing(ep.scan, r.pred_obj_id)) o.grounded_viewpoints.insert(vp);
  }
  o.stopped = r.end_reason == "stop";
  o.caption = grounding_caption(f, r);
  o.id = id;
  std::ostringstream s;
  s << "<section class='panel'><h2>" << esc(p.cell->name) << (p.cell->marks.empty() ? "" : " " + esc(p.cell->marks))
    << "</h2><p><span class='badge " << (f.outcome == Outcome::Solved ? "solved" : f.outcome == Outcome::PluginError ? "error" : "")
    << "'>" << outcome_label(f.outcome) << "</span> <span class='meta'>" << esc(scores_line(f, r)) << "</span></p>";
  if (!r.error.empty()) s << "<p class='badge error'>" << esc(r.error) << "</p>";
  s << map_svg(world.scan(ep.scan).graph, floors, o) << w_history_html(r, id) << steps_html(r, f, id)
    << prompts_html(*p.entry, id) << timings_html(*p.entry) << "</section>";
  return s.str();
}

}  // namespace

std::string episode_page(const World& world, const Episode& episode, const Floors& floors,
                         const std::vector<EpisodePanel>& panels, const std::string& root) {
  std::ostringstream s;
  s << page_head(episode.instr_id + " - mic episode", root) << "<h1>" << esc(episode.instr_id) << "</h1><p>"
    << esc(episode.instruction) << "</p><p class='meta'>scan " << esc(episode.scan) << " · start "
    << esc(episode.path.front());
  if (!panels.empty() && episode.has_goal()) {
    const EpisodeFacts& f = panels.front().facts;
    s << " · target object " << episode.obj_id << (f.target_name.empty() ? "" : " (" + esc(f.target_name) + ")")
      << ", visible from " << f.goal_viewpoints.size() << " viewpoint(s) · goal " << num(f.goal_distance) << " m away";
  }
  s << "</p><div class='cols'>";
  for (size_t n = 0; n < panels.size(); ++n) s << panel_html(world, episode, floors, panels[n], n);
  s << "</div>" << page_foot();
  return s.str();
}

std::string episode_summary(const Episode& episode, const EpisodePanel& p) {
  const EpisodeRecord& r = p.entry->record;
  std::ostringstream s;
  s << episode.instr_id << " in " << p.cell->name << ": " << outcome_label(p.facts.outcome) << "\n  "
    << scores_line(p.facts, r) << "\n  instruction: " << episode.instruction << "\n  walk:";
  for (size_t i = 0; i < r.steps.size(); ++i) {
    const StepRecord& st = r.steps[i];
    s << (i ? " ->" : "") << " [" << st.step << "] " << st.viewpoint.substr(0, 8)
      << (st.perception.room.empty() ? "" : " (" + st.perception.room + ")");
  }
  s << "\n  " << grounding_caption(p.facts, r) << "\n";
  if (!r.error.empty()) s << "  error: " << r.error << "\n";
  s << "  " << r.prompts.size() << " prompt(s), W re-planned " << (r.w_history.empty() ? 0 : r.w_history.size() - 1)
    << " time(s)\n";
  return s.str();
}

}  // namespace mic::core::report
