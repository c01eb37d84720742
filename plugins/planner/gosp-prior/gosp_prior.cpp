// gosp-prior: a no-model GOSP baseline. W_G has gosp's form,
// mic::Goal{object, room, {}, "gosp-prior"} (rendered "Goal: The target
// object is a {object}. It is usually in a {room}"), with
//   object = the target the instruction names, read with the object
//            codebook C_obj (mic/ROASP/reverie_label_name_clean.json) by
//            mic_support::ObjectLexicon::target_in_instruction: the head of
//            the noun phrase after the action verb ("Go to the bathroom and
//            clean the SINK near the tub"), whole words, singular forms on
//            both sides ("washing machines" finds "washing machine").
//            Codebook names that differ only in number ("picture",
//            "pictures") are one object, written as its singular codebook
//            name when there is one;
//   room   = the room most often predicted (mic/ROASP/room-VitB32.json, the
//            MiC authors' CLIP room per viewpoint, class names as written
//            there, e.g. "laundryroom") at the goal viewpoints of the
//            REVERIE train episodes whose target object has that clean name
//            (the target's name read from reverie/BBox/{scan}_{goal}.json,
//            made clean by the codebook, counted under its singular form).
//            One count per train episode (path), not per instruction; ties
//            go to the alphabetically first room.
// An object name that is the target of no train episode gets the most common
// goal room over all train episodes: a documented fallback, recorded as
// "gosp-prior/room-fallback" (otherwise "gosp-prior/room"). An instruction
// with no codebook name gets no W_G (recorded as an empty "gosp-prior/object").
//
// Only REVERIE_train.json feeds the prior (never val_seen/test). Run on the
// train split itself, an episode's own goal is in the prior: use it there
// only as a sanity check. Train episodes whose target is not listed at its
// goal viewpoint (27 on the release) or whose goal has no room prediction are
// skipped and counted. The prior is computed once (a few seconds) and cached
// as JSON in ctx.cache_dir(), keyed by the size and mtime of the input files
// (and of the BBox folder), so each worker's planner only reads that file.
#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>

#include "mic/base/hash.hpp"
#include "mic/base/io.hpp"
#include "mic/mic.hpp"
#include "mic/reverie/codebook.hpp"
#include "mic/reverie/navigation_goal.hpp"
#include "mic/text/prompting.hpp"
#include "mic/text/text.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kTrainEpisodesFile = "reverie/REVERIE_train.json";
constexpr const char* kBoxFolder = "reverie/BBox";
constexpr int kPriorFormat = 2;  // bump when the computation changes

using RoomCounts = std::map<std::string, int>;

struct RoomPrior {
  std::map<std::string, RoomCounts> by_target;  // object key (object_key) -> goal room -> train episodes
  RoomCounts overall;
  int goals_used = 0, goals_skipped = 0;
};

// The most common room; ties to the alphabetically first (map order).
std::pair<std::string, int> most_common(const RoomCounts& counts) {
  std::pair<std::string, int> best{"", 0};
  for (const auto& [room, n] : counts)
    if (n > best.second) best = {room, n};
  return best;
}

std::string describe(const RoomCounts& counts, std::size_t limit = 4) {
  std::vector<std::pair<std::string, int>> sorted(counts.begin(), counts.end());
  std::stable_sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  std::string out;
  for (std::size_t i = 0; i < sorted.size() && i < limit; ++i)
    out += (i ? ", " : "") + sorted[i].first + " " + std::to_string(sorted[i].second);
  if (sorted.size() > limit) out += ", ...";
  return out;
}

// A codebook or instruction text as singular words ("Washing#Machines" ->
// washing, machine); object_key joins them ("washing machine").
std::vector<std::string> singular_words(const std::string& text) {
  std::vector<std::string> out = mic_support::words(mic_support::normalize_name(text));
  for (auto& w : out) w = mic_support::singular(w);
  return out;
}

std::string object_key(const std::string& name) {
  std::string key;
  for (const auto& w : singular_words(name)) key += (key.empty() ? "" : " ") + w;
  return key;
}

RoomPrior compute_prior(const std::string& episodes_file, const std::string& box_folder,
                        const std::string& rooms_file, const mic_support::ObjectCodebook& codebook) {
  using mic::base::InputError;
  const json episodes = mic::base::read_json(episodes_file);
  if (!episodes.is_array()) throw InputError(episodes_file, "", "expected a list of episodes");
  const mic_support::ViewpointLabels rooms = mic_support::read_viewpoint_labels(rooms_file);
  RoomPrior prior;
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    const json& e = episodes[i];
    const std::string where = "[" + std::to_string(i) + "]";
    if (!e.is_object() || !e.contains("scan") || !e["scan"].is_string() || !e.contains("path") ||
        !e["path"].is_array() || e["path"].empty() || !e["path"].back().is_string() || !e.contains("objId") ||
        !e["objId"].is_number_integer()) {
      throw InputError(episodes_file, where, "expected an episode with \"scan\", a non-empty \"path\" and \"objId\"");
    }
    const std::string scan = e["scan"], goal = e["path"].back();
    const std::string box_file = (fs::path(box_folder) / (scan + "_" + goal + ".json")).string();
    const json boxes = mic::base::read_json(box_file);
    if (!boxes.is_object() || !boxes.contains(goal) || !boxes[goal].is_object())
      throw InputError(box_file, goal, "expected the objects visible from viewpoint " + goal);
    const std::string obj = std::to_string(e["objId"].get<long long>());
    const json& at_goal = boxes[goal];
    const auto room = rooms.find(mic_support::viewpoint_key(scan, goal));
    if (!at_goal.contains(obj) || !at_goal[obj].contains("name") || !at_goal[obj]["name"].is_string() ||
        room == rooms.end() || room->second.empty()) {
      ++prior.goals_skipped;
      continue;
    }
    const std::string& goal_room = room->second.front();
    ++prior.by_target[object_key(codebook.clean(at_goal[obj]["name"].get<std::string>()))][goal_room];
    ++prior.overall[goal_room];
    ++prior.goals_used;
  }
  if (prior.goals_used == 0) throw InputError(episodes_file, "", "no train episode gave a goal room");
  return prior;
}

json to_json(const RoomPrior& p, const json& inputs) {
  return {{"format", kPriorFormat}, {"inputs", inputs},           {"goals_used", p.goals_used},
          {"goals_skipped", p.goals_skipped}, {"overall", p.overall}, {"by_target", p.by_target}};
}

RoomPrior from_json(const json& j) {
  RoomPrior p;
  p.by_target = j.at("by_target").get<std::map<std::string, RoomCounts>>();
  p.overall = j.at("overall").get<RoomCounts>();
  p.goals_used = j.at("goals_used").get<int>();
  p.goals_skipped = j.at("goals_skipped").get<int>();
  return p;
}

json file_stamp(const std::string& path) {
  std::error_code ec;
  const auto mtime = fs::last_write_time(path, ec);
  if (ec) throw mic::base::InputError(path, "", "missing (" + ec.message() + ")");
  const auto size = fs::is_regular_file(path) ? fs::file_size(path) : 0;
  return {{"file", path}, {"size", size}, {"mtime", static_cast<long long>(mtime.time_since_epoch().count())}};
}

// The prior for these inputs: from the cache file whose name carries the
// inputs' key, else computed and cached. One plugin library serves all
// workers of a process, so the lock makes concurrent constructions compute
// once and read the file after.
std::shared_ptr<const RoomPrior> load_prior(mic::PluginContext& ctx, const mic_support::ObjectCodebook& codebook,
                                            const std::string& codebook_file) {
  const std::string episodes = ctx.data_path(kTrainEpisodesFile), boxes = ctx.data_path(kBoxFolder),
                    rooms = ctx.data_path(mic_support::kRoomLabelsFile);
  const json inputs =
      json::array({file_stamp(episodes), file_stamp(boxes), file_stamp(rooms), file_stamp(codebook_file)});
  const std::string key = mic::base::hex64(mic::fnv1a(std::to_string(kPriorFormat) + inputs.dump()));
  const std::string cache_file = (fs::path(ctx.cache_dir()) / "gosp-prior" / ("room_prior-" + key + ".json")).string();

  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  if (fs::exists(cache_file)) {
    try {
      const json cached = mic::base::read_json(cache_file);
      if (cached.value("format", 0) == kPriorFormat && cached.value("inputs", json()) == inputs)
        return std::make_shared<RoomPrior>(from_json(cached));
    } catch (const std::exception&) {
      // An unreadable cache file is recomputed and replaced below.
    }
  }
  auto fresh = std::make_shared<RoomPrior>(compute_prior(episodes, boxes, rooms, codebook));
  mic::base::write_atomic(cache_file, to_json(*fresh, inputs).dump(1));
  return fresh;
}

// A codebook object: the clean name W_G shows and its key.
struct Name {
  std::string text, key;
};

class GoalPriorPlanner : public mic::Planner {
 public:
  GoalPriorPlanner(const mic::Params&, mic::PluginContext& ctx)
      : codebook_file_(ctx.data_path(mic_support::kObjectCodebookFile)),
        codebook_(mic_support::ObjectCodebook::load(codebook_file_)),
        lexicon_(codebook_.class_names()) {
    for (const auto& name : codebook_.class_names()) {
      const std::string key = object_key(name);
      if (key.empty()) continue;
      auto [it, fresh] = by_key_.emplace(key, names_.size());
      if (fresh) {
        names_.push_back({name, key});
      } else if (mic_support::normalize_name(name) == key) {
        names_[it->second].text = name;  // the singular spelling names the object
      }
    }
    prior_ = load_prior(ctx, codebook_, codebook_file_);
    overall_ = most_common(prior_->overall);
  }

  // The target object the instruction names (nullptr when none).
  const Name* target_object(const std::string& instruction) const {
    const std::string name = lexicon_.target_in_instruction(instruction);
    const auto it = by_key_.find(object_key(name));
    return name.empty() || it == by_key_.end() ? nullptr : &names_[it->second];
  }

  void begin_episode(const mic::EpisodeView& episode, mic::Instruction& w,
                     std::vector<mic::PromptRecord>& prompts) override {
    const Name* found = target_object(episode.instruction);
    const std::string object = found ? found->text : "";
    prompts.push_back({"gosp-prior/object", episode.instruction, object, false});
    if (!found) return;
    const auto it = prior_->by_target.find(found->key);
    std::string room;
    if (it != prior_->by_target.end()) {
      const auto [best, n] = most_common(it->second);
      room = best;
      int total = 0;
      for (const auto& [r, k] : it->second) total += k;
      prompts.push_back({"gosp-prior/room",
                         "room prior for '" + object + "': " + std::to_string(total) + " train goals (" +
                             describe(it->second) + ")",
                         room, false});
    } else {
      room = overall_.first;
      prompts.push_back({"gosp-prior/room-fallback",
                         "room prior for '" + object + "': no train episode has this target; fallback: the most "
                         "common room of all " + std::to_string(prior_->goals_used) + " train goals (" +
                             describe(prior_->overall) + ")",
                         room, false});
    }
    w.goal = mic::Goal{object, room, {}, "gosp-prior"};
  }

 private:
  std::string codebook_file_;
  mic_support::ObjectCodebook codebook_;
  mic_support::ObjectLexicon lexicon_;
  std::vector<Name> names_;  // one per object key, codebook order
  std::map<std::string, std::size_t> by_key_;  // object key -> index in names_
  std::shared_ptr<const RoomPrior> prior_;
  std::pair<std::string, int> overall_;
};

}  // namespace

MIC_PLUGIN(GoalPriorPlanner, "gosp-prior", "1.0.0",
           "no-model GOSP baseline: object = the target the instruction names (codebook), room = its most common "
           "goal room in REVERIE train");
