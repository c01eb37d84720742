#include "mic/reverie/navigation_goal.hpp"

#include <algorithm>
#include <cctype>
#include <set>
#include <unordered_set>

#include "mic/text/text.hpp"

namespace mic_support {
namespace {

std::vector<std::string> singular_words(const std::string& text) {
  std::vector<std::string> out = words(text);
  for (auto& w : out) w = singular(w);
  return out;
}

std::string join_words(const std::vector<std::string>& w, std::size_t begin, std::size_t end) {
  std::string out;
  for (std::size_t i = begin; i < end; ++i) {
    if (i > begin) out += ' ';
    out += w[i];
  }
  return out;
}

// Room phrases (singular words) -> MiC room class keys. The classes are those
// of room-VitB32.json; the phrases are how REVERIE instructions and language
// models name them.
struct RoomPhrase {
  const char* phrase;
  std::vector<std::string> keys;
};
const std::vector<RoomPhrase>& room_phrases() {
  static const std::vector<RoomPhrase> table = {
      {"living room", {"familyroom", "lounge"}}, {"family room", {"familyroom"}},
      {"tv room", {"familyroom", "lounge"}}, {"television room", {"familyroom", "lounge"}},
      {"den", {"familyroom"}}, {"sitting room", {"lounge", "familyroom"}},
      {"sitting area", {"lounge", "familyroom"}}, {"lounge", {"lounge", "familyroom"}},
      {"familyroom", {"familyroom"}}, {"foyer", {"entryway"}}, {"entryway", {"entryway"}},
      {"entry way", {"entryway"}}, {"entry", {"entryway"}}, {"entrance", {"entryway"}},
      {"lobby", {"entryway"}}, {"front door", {"entryway"}}, {"bathroom", {"bathroom", "toilet"}},
      {"bath room", {"bathroom", "toilet"}}, {"restroom", {"bathroom", "toilet"}},
      {"washroom", {"bathroom", "toilet"}}, {"powder room", {"toilet", "bathroom"}},
      {"half bath", {"toilet", "bathroom"}}, {"toilet room", {"toilet", "bathroom"}},
      {"bedroom", {"bedroom"}}, {"bed room", {"bedroom"}}, {"guest room", {"bedroom"}},
      {"nursery", {"bedroom"}}, {"kitchen", {"kitchen"}}, {"dining room", {"diningroom", "diningbooth"}},
      {"dining area", {"diningroom", "diningbooth"}}, {"breakfast nook", {"diningbooth", "kitchen"}},
      {"hallway", {"hallway"}}, {"hall", {"hallway"}}, {"corridor", {"hallway"}},
      {"landing", {"hallway", "stairs"}}, {"stair", {"stairs"}}, {"staircase", {"stairs"}},
      {"stairway", {"stairs"}}, {"stairwell", {"stairs"}}, {"porch", {"porch", "outdoor"}},
      {"balcony", {"porch", "outdoor"}}, {"deck", {"porch", "outdoor"}}, {"terrace", {"porch", "outdoor"}},
      {"patio", {"porch", "outdoor"}}, {"veranda", {"porch", "outdoor"}}, {"outside", {"outdoor", "porch"}},
      {"outdoor", {"outdoor", "porch"}}, {"yard", {"outdoor", "porch"}}, {"backyard", {"outdoor", "porch"}},
      {"garden", {"outdoor", "porch"}}, {"pool", {"outdoor", "spa"}},
      {"laundry room", {"laundryroom", "utilityroom"}}, {"laundry", {"laundryroom", "utilityroom"}},
      {"mudroom", {"laundryroom", "utilityroom"}}, {"utility room", {"utilityroom", "laundryroom"}},
      {"storage room", {"utilityroom", "closet"}}, {"office", {"office", "library"}},
      {"study", {"office", "library"}}, {"library", {"library", "office"}}, {"meeting room", {"meetingroom"}},
      {"conference room", {"meetingroom"}}, {"rec room", {"recroom"}}, {"recreation room", {"recroom"}},
      {"game room", {"recroom"}}, {"billiard room", {"recroom"}}, {"playroom", {"recroom"}},
      {"play room", {"recroom"}}, {"gym", {"gym"}}, {"workout room", {"gym"}}, {"exercise room", {"gym"}},
      {"spa", {"spa"}}, {"sauna", {"spa"}}, {"massage room", {"spa"}}, {"garage", {"garage"}},
      {"closet", {"closet"}}, {"wardrobe", {"closet"}}, {"classroom", {"classroom"}}};
  return table;
}

// The room phrase starting at word `i`, longest first; nullptr when none.
const RoomPhrase* room_phrase_at(const std::vector<std::string>& w, std::size_t i, std::size_t* length = nullptr) {
  const RoomPhrase* best = nullptr;
  std::size_t best_len = 0;
  for (const auto& rp : room_phrases()) {
    const std::vector<std::string> p = words(rp.phrase);
    if (p.size() <= best_len || i + p.size() > w.size()) continue;
    if (std::equal(p.begin(), p.end(), w.begin() + static_cast<long>(i))) {
      best = &rp;
      best_len = p.size();
    }
  }
  if (length) *length = best_len;
  return best;
}

std::vector<std::string> first_room_in_words(const std::vector<std::string>& w, std::size_t from, std::size_t to) {
  for (std::size_t i = from; i < std::min(to, w.size()); ++i) {
    if (const RoomPhrase* rp = room_phrase_at(w, i)) return rp->keys;
  }
  return {};
}

// Verbs that name what to do with the target (REVERIE's second clause), as
// opposed to navigation verbs (go, walk, head, enter, ...).
const std::unordered_set<std::string>& action_verbs() {
  static const std::unordered_set<std::string> verbs = {
      "bring", "clean", "turn", "pick", "open", "dust", "remove", "take", "pull", "sit", "wipe", "move",
      "look", "water", "check", "empty", "grab", "get", "put", "fluff", "straighten", "fill", "polish",
      "replace", "fetch", "make", "wash", "clear", "close", "change", "push", "tell", "flush", "touch",
      "fix", "place", "switch", "fold", "stand", "refill", "vacuum", "refold", "set", "throw", "adjust",
      "lift", "retrieve", "sweep", "find", "tidy", "use", "locate", "rinse", "admire", "destroy", "unplug",
      "scrub", "inspect", "gaze", "flip", "collect", "hang", "drain", "determine", "paint", "rotate",
      "read", "press", "answer", "see", "organize", "arrange", "dry", "lay", "plug", "sort", "shut", "spray",
      "feed", "count", "lower", "raise", "carry", "deliver", "lock", "unlock", "rearrange", "reposition",
      "examine", "observe", "view", "test", "tighten", "shine", "sanitize", "disinfect", "mop", "brush",
      "rub", "plump", "kneel", "lie", "relax", "watch", "play", "cover", "uncover", "sanitise", "organise"};
  return verbs;
}

// Words that end the noun phrase of the target ("the towel ON the rack").
const std::unordered_set<std::string>& phrase_ends() {
  static const std::unordered_set<std::string> ends = {
      "on", "in", "under", "by", "next", "near", "nearer", "nearest", "that", "which", "from", "to", "with",
      "above", "below", "at", "closest", "closer", "furthest", "farthest", "beside", "behind", "front", "over",
      "between", "across", "against", "inside", "outside", "along", "who", "where", "and", "of", "for",
      "beneath", "underneath", "opposite", "facing", "right", "left", "so", "if", "into", "onto", "off"};
  return ends;
}

}  // namespace

std::string room_key(const std::string& label) {
  std::string out;
  for (unsigned char c : label) {
    if (std::isalnum(c)) out += static_cast<char>(std::tolower(c));
  }
  return out;
}

std::vector<std::string> first_room_in_text(const std::string& text) {
  const auto w = singular_words(text);
  return first_room_in_words(w, 0, w.size());
}

ObjectLexicon::ObjectLexicon(const std::vector<std::string>& names) {
  for (const auto& name : names) {
    const auto w = singular_words(normalize_name(name));
    if (w.empty()) continue;
    by_phrase_.emplace(join_words(w, 0, w.size()), name);
    max_words_ = std::max(max_words_, w.size());
  }
}

std::vector<ObjectLexicon::Match> ObjectLexicon::matches(const std::vector<std::string>& w) const {
  std::vector<Match> out;
  for (std::size_t i = 0; i < w.size(); ++i) {
    for (std::size_t j = std::min(w.size(), i + max_words_); j > i; --j) {
      auto it = by_phrase_.find(join_words(w, i, j));
      if (it != by_phrase_.end()) out.push_back({i, j, it->second});
    }
  }
  return out;
}

std::vector<std::string> ObjectLexicon::names_in_text(const std::string& text) const {
  const auto w = singular_words(text);
  std::vector<std::string> out;
  std::size_t covered = 0;  // longest match at each position, no overlaps
  for (const auto& m : matches(w)) {
    if (m.begin < covered) continue;
    out.push_back(m.name);
    covered = m.end;
  }
  return out;
}

std::string ObjectLexicon::target_in_instruction(const std::string& instruction) const {
  const auto w = singular_words(instruction);
  const auto all = matches(w);
  if (all.empty()) return "";
  std::size_t verb = w.size();
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (action_verbs().count(w[i])) {
      verb = i;
      break;
    }
  }
  if (verb < w.size()) {
    // The phrase runs from the verb (its particle skipped: "pick UP the") to
    // the first word that starts a modifier.
    std::size_t end = w.size();
    for (std::size_t k = verb + 2; k < w.size(); ++k) {
      if (phrase_ends().count(w[k])) {
        end = k;
        break;
      }
    }
    const Match* head = nullptr;  // ends last, then longest
    const Match* first_after = nullptr;
    for (const auto& m : all) {
      if (m.begin <= verb) continue;
      if (!first_after || m.begin < first_after->begin) first_after = &m;
      if (m.end > end) continue;
      if (!head || m.end > head->end || (m.end == head->end && m.begin < head->begin)) head = &m;
    }
    if (head) return head->name;
    if (first_after) return first_after->name;
  }
  const Match* longest = &all.front();
  for (const auto& m : all) {
    if (m.end - m.begin > longest->end - longest->begin) longest = &m;
  }
  return longest->name;
}

double name_match(const std::string& target, const std::string& label) {
  const auto t = singular_words(normalize_name(target));
  const auto l = singular_words(normalize_name(label));
  if (t.empty() || l.empty()) return 0.0;
  if (t == l) return 1.0;
  // Compounds written apart or together ("trash can" ~ "trashcan").
  if (join_words(t, 0, t.size()).size() > 3) {
    std::string tj, lj;
    for (const auto& x : t) tj += x;
    for (const auto& x : l) lj += x;
    if (tj == lj) return 1.0;
  }
  const std::set<std::string> ts(t.begin(), t.end()), ls(l.begin(), l.end());
  std::size_t shared = 0;
  for (const auto& x : ts) shared += ls.count(x);
  if (shared == 0) return 0.0;
  const double jaccard = static_cast<double>(shared) / static_cast<double>(ts.size() + ls.size() - shared);
  return t.back() == l.back() ? 0.5 + 0.5 * jaccard : 0.5 * jaccard;
}

StepCue parse_step(const std::string& step) {
  StepCue cue;
  const auto w = singular_words(step);
  auto has = [&w](const char* x) { return std::find(w.begin(), w.end(), x) != w.end(); };
  const bool stairs = has("stair") || has("staircase") || has("stairway") || has("step") || has("flight");
  if (has("upstair") || has("ascend") || has("climb") || (has("up") && stairs)) cue.vertical = +1;
  if (has("downstair") || has("descend") || (has("down") && stairs)) cue.vertical = -1;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const bool exit = w[i] == "exit" || w[i] == "leave" || (w[i] == "out" && i + 1 < w.size() && w[i + 1] == "of");
    const bool enter = w[i] == "enter" || w[i] == "into" || w[i] == "inside" || w[i] == "to";
    if (exit && cue.exit_rooms.empty()) cue.exit_rooms = first_room_in_words(w, i + 1, i + 5);
    if (enter && cue.enter_rooms.empty()) cue.enter_rooms = first_room_in_words(w, i + 1, i + 5);
  }
  return cue;
}

}  // namespace mic_support
