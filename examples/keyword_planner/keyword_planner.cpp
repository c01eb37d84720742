// keyword: an LLM-free counterpart of GOSP, as an out-of-tree example.
// It finds a known object name in the high-level instruction and sets the
// goal W_G as fields, mic::Goal{object, room, {}, "keyword"}, which policies
// read like GOSP's and mic::render_goal writes in GOSP's wording:
//   "Empty the washing machine on level one" ->
//   {object "washing machine", room "laundry room"}, rendered
//   "Goal: The target object is a washing machine. It is usually in a laundry room"
// The object -> room table is a parameter, so an ablation can compare a
// hand-made prior with the language model's. An instruction that names no
// known object gets no W_G (W = [W_I]), exactly as the hli baseline.
#include <stdexcept>
#include <string>
#include <vector>

#include "mic/mic.hpp"
#include "mic/text/text.hpp"

namespace {

// "towels" and "boxes" name a towel and a box.
bool same_word(const std::string& said, const std::string& known) {
  if (said == known) return true;
  auto plural = [&](const std::string& suffix) { return said == known + suffix; };
  return plural("s") || plural("es");
}

struct Entry {
  std::string object, room;
  std::vector<std::string> words;
};

class KeywordPlanner : public mic::Planner {
 public:
  KeywordPlanner(const mic::Params& params, mic::PluginContext&) : mention_room_(params.get_bool("mention_room")) {
    for (const auto& item : params.get_list("objects")) {
      const auto eq = item.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) {
        throw std::invalid_argument("planner/keyword: parameter 'objects': entry '" + item +
                                    "' is not of the form object=room");
      }
      Entry e{item.substr(0, eq), item.substr(eq + 1), mic_support::words(item.substr(0, eq))};
      if (e.words.empty()) throw std::invalid_argument("planner/keyword: entry '" + item + "' names no object");
      table_.push_back(std::move(e));
    }
  }

  void begin_episode(const mic::EpisodeView& episode, mic::Instruction& w,
                     std::vector<mic::PromptRecord>&) override {
    const Entry* best = nullptr;
    std::size_t best_at = 0;
    const auto said = mic_support::words(episode.instruction);
    // The longest match wins ("washing machine" over "machine"), then the
    // earliest in the instruction (the verb's object usually comes first).
    for (const auto& e : table_) {
      for (std::size_t at = 0; at + e.words.size() <= said.size(); ++at) {
        bool match = true;
        for (std::size_t k = 0; match && k < e.words.size(); ++k) match = same_word(said[at + k], e.words[k]);
        if (!match) continue;
        if (!best || e.words.size() > best->words.size() || (e.words.size() == best->words.size() && at < best_at)) {
          best = &e;
          best_at = at;
        }
        break;
      }
    }
    if (!best) return;
    w.goal = mic::Goal{best->object, mention_room_ ? best->room : "", {}, "keyword"};
  }

 private:
  bool mention_room_;
  std::vector<Entry> table_;
};

}  // namespace

MIC_PLUGIN(KeywordPlanner, "keyword", "1.0.0",
           "W_G from a keyword match: the first known object named in W_I, and its usual room",
           mic::param("objects",
                      std::vector<std::string>{
                          "washing machine=laundry room", "dryer=laundry room", "towel=bathroom", "toilet=bathroom",
                          "bathtub=bathroom", "shower=bathroom", "sink=bathroom", "mirror=bathroom",
                          "pillow=bedroom", "bed=bedroom", "refrigerator=kitchen", "fridge=kitchen",
                          "oven=kitchen", "stove=kitchen", "dishwasher=kitchen", "sofa=living room",
                          "couch=living room", "fireplace=living room", "television=living room",
                          "dining table=dining room", "desk=office", "bookshelf=office", "plant=living room",
                          "picture=hallway", "car=garage"},
                      "object=room pairs; object names may have several words"),
           mic::param("mention_room", true, "give the goal the object's usual room (\"It is usually in a ROOM\")"));
