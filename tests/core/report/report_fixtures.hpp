// A small two-floor house for the report's unit tests, and episode records
// written by hand:
//
//   floor 1 (z 1.5):  v0 - v1 - v2 - v3      (2 m apart along x)
//                                     |
//   stairs (z 3.2):                  v4
//                                     |
//   floor 2 (z 4.5):            v6 - v5
//
// The target (object 50, "washing machine") is visible from v3 only; object
// 60 ("towel") from v3 and v2; the episode starts at v0 and its goal is v3.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "runner/episode_loop.hpp"
#include "world/world.hpp"

namespace mic::report_test {

inline std::string vp(int i) { return "v" + std::to_string(i); }

inline std::shared_ptr<const core::World> two_floor_world() {
  using namespace mic::core;
  std::vector<std::string> ids;
  for (int i = 0; i < 7; ++i) ids.push_back(vp(i));
  const std::vector<Position> pos = {{0, 0, 1.5}, {2, 0, 1.5}, {4, 0, 1.5}, {6, 0, 1.5},
                                     {6, 2, 3.2}, {6, 4, 4.5}, {4, 4, 4.5}};
  auto scan = std::make_shared<const Scan>(NavGraph::from_edges("house", ids, pos, {{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}, {5, 6}}));
  ObjectIndex objects;
  auto obj = [](int id, const std::string& name) { return AnnotatedObject{{id, {0}, {{0, 0, 1, 1}}}, name}; };
  objects.add("house", vp(3), {obj(50, "washing machine"), obj(60, "towel")});
  objects.add("house", vp(2), {obj(60, "towel")});
  Episode ep;
  ep.instr_id = "7_50_0";
  ep.id = "7_50";
  ep.scan = "house";
  ep.path = {vp(0), vp(1), vp(2), vp(3)};
  ep.obj_id = 50;
  ep.instruction = "Empty the <washing machine> & fold the towels";
  return std::make_shared<const World>(std::map<std::string, std::shared_ptr<const Scan>>{{"house", scan}},
                                       std::map<std::string, std::vector<Episode>>{{"val_seen", {ep}}}, objects);
}

// A record that decided at the trajectory indexes `decisions` of the walk
// `walk` (viewpoint numbers), moving to the next decision's viewpoint, then
// (when `stop_obj` > -2) stopping there with that object.
inline core::EpisodeRecord walked(const std::vector<int>& walk, const std::vector<int>& decisions, int stop_obj,
                                  const std::string& end_reason) {
  core::EpisodeRecord r;
  r.instr_id = "7_50_0";
  for (int i : walk) r.trajectory.push_back({vp(i), 0.0, 0.0});
  for (size_t s = 0; s < decisions.size(); ++s) {
    core::StepRecord st;
    st.step = static_cast<int>(s);
    st.viewpoint = vp(walk[decisions[s]]);
    st.candidates = {vp(walk[decisions[s]] == 0 ? 1 : walk[decisions[s]] - 1)};
    st.perception.room = "laundry room";
    st.perception.room_score = 0.5;
    st.perception.objects = {{"washer", 0.7}};
    st.perception.toward_candidates = {{{"door", 0.4}}};
    const bool last = s + 1 == decisions.size();
    st.action = !last ? mic::Action::move(vp(walk[decisions[s + 1]])) : mic::Action::stop(stop_obj);
    if (last && stop_obj < -1) break;  // ran out: no decision recorded at the end
    r.steps.push_back(st);
  }
  r.pred_obj_id = end_reason == "stop" ? stop_obj : -1;
  r.actions = static_cast<int>(decisions.size()) - 1;  // one action per move, however far
  r.end_reason = end_reason;
  r.w.high_level = "Empty the <washing machine> & fold the towels";
  r.w_history.push_back({-1, r.w});
  return r;
}

}  // namespace mic::report_test
