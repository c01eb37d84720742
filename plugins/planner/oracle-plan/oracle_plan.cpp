// oracle-plan: the upper bound of planning, what a perfect language model
// could put in W. It reads ground truth (kReadsOracle) and the annotated
// object names (kReadsAnnotations), so its rows are marked "(oracle,
// annotations)":
//   W_G = mic::Goal{object, room, {}, "oracle-plan"}: object = the target's
//         annotated name at the goal viewpoint; room = the room label of the
//         goal viewpoint in `room_file`;
//   W_S = one step per room change along the shortest path from the start
//         to the goal, in the MiC demonstration set's wording ("go to the
//         kitchen"), the last one ending "and stop near the {object}" (a
//         path that stays in one room: the single step "stop near the ...").
// `parts: [goal]`, `[steps]` or both (the default) chooses what is written.
// A target not annotated at its goal viewpoint (7 of val_seen's 1,384
// episodes) has no name: W_G stays empty and the steps end without it.
//
// The room labels: the contract lets a planner see the perception only where
// the agent stands, not ask the cell's perceiver about the goal viewpoint. So
// the labels come from `room_file`, by default the MiC authors' CLIP rooms
// (mic/ROASP/room-VitB32.json), the file the perceiver roasp-clip-labels
// reads: for cells with that perceiver they are exactly the rooms it gives
// (with another perceiver, point room_file at the labels it uses). Class
// names that run words together are written as words ("laundryroom" ->
// "laundry room"; policies compare rooms by their letters only).
// What was read is recorded with the episode ("oracle-plan" record).
#include <stdexcept>
#include <unordered_map>

#include "mic/mic.hpp"
#include "mic/reverie/codebook.hpp"

namespace {

// The MiC CLIP class names that run words together, as words (the others,
// "kitchen", "bathroom", "dining room", are words already).
std::string room_words(const std::string& label) {
  static const std::unordered_map<std::string, std::string> words = {
      {"familyroom", "family room"}, {"meetingroom", "meeting room"}, {"utilityroom", "utility room"},
      {"laundryroom", "laundry room"}, {"recroom", "rec room"},       {"other-room", "other room"},
      {"entry-way", "entryway"},       {"diningbooth", "dining booth"}};
  const auto it = words.find(label);
  return it == words.end() ? label : it->second;
}

class OraclePlanner : public mic::Planner {
 public:
  OraclePlanner(const mic::Params& p, mic::PluginContext& ctx)
      : oracle_(ctx.oracle()), annotations_(ctx.annotations()), room_file_(ctx.data_path(p.get_string("room_file"))),
        rooms_(mic_support::read_viewpoint_labels(room_file_)) {
    if (!oracle_ || !annotations_)
      throw std::runtime_error("oracle-plan: the context offers no mic::Oracle or mic::Annotations (the descriptor "
                               "declares both; is the core granting them?)");
    const auto& parts = p.get_list("parts");
    if (parts.empty()) throw std::runtime_error("parameter 'parts': expected [goal], [steps] or [goal, steps]");
    for (const auto& part : parts) {
      if (part == "goal") goal_ = true;
      else if (part == "steps") steps_ = true;
      else throw std::runtime_error("parameter 'parts': unknown part '" + part + "' (known: goal, steps)");
    }
  }

  void begin_episode(const mic::EpisodeView& episode, mic::Instruction& w,
                     std::vector<mic::PromptRecord>& prompts) override {
    const mic::GroundTruth truth = oracle_->ground_truth(episode.instr_id);
    if (truth.path.empty()) throw std::runtime_error("oracle-plan: no ground-truth path for " + episode.instr_id);
    const std::string& goal_vp = truth.path.back();
    const std::string object = annotations_->object_name(episode.scan, goal_vp, truth.obj_id);
    const auto path = oracle_->shortest_path(episode.scan, episode.start_viewpoint, goal_vp);
    std::vector<std::string> rooms;  // along the path, consecutive repeats merged
    for (const auto& vp : path) {
      const std::string r = room_words(room_at(episode.scan, vp));
      if (!r.empty() && (rooms.empty() || rooms.back() != r)) rooms.push_back(r);
    }
    const std::string goal_room = room_words(room_at(episode.scan, goal_vp));
    if (goal_ && !object.empty()) w.goal = mic::Goal{object, goal_room, {}, "oracle-plan"};
    if (steps_) add_steps(rooms, object, w);
    std::string seen = "object " + std::to_string(truth.obj_id) + " '" + object + "' at " + goal_vp + " (room '" +
                       goal_room + "'); rooms along the shortest path:";
    for (const auto& r : rooms) seen += " " + r + (&r == &rooms.back() ? "" : " >");
    prompts.push_back({"oracle-plan", "ground truth of " + episode.instr_id, seen, false});
  }

 private:
  const std::string& room_at(const std::string& scan, const std::string& vp) const {
    const auto it = rooms_.find(mic_support::viewpoint_key(scan, vp));
    if (it == rooms_.end() || it->second.empty())
      throw std::runtime_error(room_file_ + ": no room for viewpoint '" + mic_support::viewpoint_key(scan, vp) + "'");
    return it->second.front();
  }

  // One step per room entered after the start's; the target closes the last.
  static void add_steps(const std::vector<std::string>& rooms, const std::string& object, mic::Instruction& w) {
    const std::string origin = "oracle-plan/shortest-path";
    for (std::size_t i = 1; i < rooms.size(); ++i) w.steps.push_back({"go to the " + rooms[i], origin});
    if (object.empty()) return;
    if (w.steps.empty()) w.steps.push_back({"stop near the " + object, origin});
    else w.steps.back().text += " and stop near the " + object;
  }

  const mic::Oracle* oracle_;
  const mic::Annotations* annotations_;
  std::string room_file_;
  mic_support::ViewpointLabels rooms_;
  bool goal_ = false, steps_ = false;
};

}  // namespace

MIC_PLUGIN(OraclePlanner, "oracle-plan", "1.0.0",
           "upper bound of planning: W_G from the target's annotated name and the goal's room, W_S one step per room "
           "change along the shortest path (reads ground truth and annotations)",
           mic::capability(mic::kReadsOracle | mic::kReadsAnnotations),
           mic::param("parts", std::vector<std::string>{"goal", "steps"}, "what to write: goal (W_G), steps (W_S)"),
           mic::param("room_file", mic_support::kRoomLabelsFile,
                      "room per viewpoint, under the data root (default: what roasp-clip-labels reads)"));
