// What a training-free policy reads from the text of W: the target object an
// instruction W_I names, the rooms a phrase names, the cue of one step of W_S,
// and how well a perceived or annotated object name matches the target. W_G
// needs none of this: mic::Goal holds its object and room as fields.
//
// Names are compared as words: lower case, '#' and '_' as spaces, each word
// singular ("Pictures" ~ "picture", "kitchen#cabinet" ~ "kitchen cabinets").
// Rooms are compared as keys: the room class with everything but letters
// and digits removed ("entry-way" -> "entryway", "dining room" ->
// "diningroom"), so the MiC CLIP classes, W_G's free-text room and the
// words of an instruction meet in one vocabulary.
#pragma once

#include <string>
#include <unordered_map>
#include <vector>

namespace mic_support {

// "Dining Room" / "dining-room" -> "diningroom".
std::string room_key(const std::string& label);

// The room keys of the first room phrase in `text` (synonyms included:
// "living room" -> familyroom, lounge; "foyer" -> entryway; "restroom" ->
// bathroom, toilet), or empty when it names none. Keys are those of the
// MiC room classes (mic_support::room_classes).
std::vector<std::string> first_room_in_text(const std::string& text);

// Object names that can be found as phrases in an instruction.
class ObjectLexicon {
 public:
  explicit ObjectLexicon(const std::vector<std::string>& names);
  // The target object of a REVERIE instruction ("Go to the X and <verb> the
  // <target> on/near/... the Y"): the head of the first noun phrase after
  // the first action verb (bring, clean, open, ...), i.e. the longest name
  // ending last in that phrase; else the first name after the verb; else
  // the longest name in the instruction. Returns the lexicon's name, or ""
  // when the instruction contains none.
  std::string target_in_instruction(const std::string& instruction) const;
  // Every lexicon name occurring in `text` (longest match at each position).
  std::vector<std::string> names_in_text(const std::string& text) const;

 private:
  struct Match {
    std::size_t begin, end;  // word positions [begin, end)
    std::string name;
  };
  std::vector<Match> matches(const std::vector<std::string>& singular_words) const;

  std::unordered_map<std::string, std::string> by_phrase_;  // singular words joined by ' ' -> name
  std::size_t max_words_ = 1;
};

// How well `label` names `target`, in [0, 1]: 1 for the same words (up to
// plural and '#'), 0.5 + 0.5 * Jaccard(words) for the same head noun
// ("table" ~ "coffee table": 0.75), 0.5 * Jaccard otherwise, 0 without a
// shared word.
double name_match(const std::string& target, const std::string& label);

// The navigational cue of one step of W_S, from its text (mic::Step::text,
// e.g. "Walk up the stairs"; no "Step k:" label).
struct StepCue {
  int vertical = 0;                     // +1 up the stairs, -1 down, 0 neither
  std::vector<std::string> exit_rooms;  // "exit/leave the bedroom": room keys to leave
  std::vector<std::string> enter_rooms; // "enter/go into the kitchen": room keys to reach
};
StepCue parse_step(const std::string& step);

}  // namespace mic_support
