// What the learned policy's model reads at one decision, built the same way
// in training and at evaluation: the tokens of W (with a segment per part),
// one token per node of the episode's graph memory (DUET's global action
// space; token 0 is STOP) carrying the labels seen there or toward it, and
// one token per object visible where the agent stands.
//
// Labels are words of what was perceived: the perceiver's labels (room,
// objects, objects toward a candidate) always, and with `object_names:
// annotations` the annotated names of the objects in view (read through
// mic::Annotations, so that the row is marked). Without annotations the
// objects here carry ids, views and boxes only.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "mic/features/duet_hdf5.hpp"
#include "mic/plugin.hpp"
#include "mic/navigation/graph_memory.hpp"
#include "mic/reverie/navigation_goal.hpp"
#include "mic/types.hpp"

namespace mic_learned {

// Word ids: 0 padding, 1 [CLS], 2 [SEP], then the vocabulary's words, then
// `oov_buckets` ids that unknown words hash into (so the planners' words
// never seen in training still differ from each other).
class Vocabulary {
 public:
  static constexpr int kPad = 0, kCls = 1, kSep = 2, kFirstWord = 3;

  Vocabulary() = default;
  Vocabulary(std::vector<std::string> words, int oov_buckets);
  // Words with at least `min_count` occurrences, most frequent first (ties by word).
  static Vocabulary build(const std::map<std::string, int>& counts, int min_count, int oov_buckets);
  // One word per line, as to_text() writes it.
  static Vocabulary parse(const std::string& text, int oov_buckets);
  std::string to_text() const;

  int id(const std::string& word) const;
  std::vector<int> ids(const std::string& text) const;  // mic_support::words(text), each looked up
  int size() const { return kFirstWord + static_cast<int>(words_.size()) + oov_buckets_; }
  const std::vector<std::string>& words() const { return words_; }

 private:
  std::vector<std::string> words_;
  std::unordered_map<std::string, int> index_;
  int oov_buckets_ = 1;
};

inline constexpr int kLabelWords = 4;     // words kept per label ("kitchen cabinet door")
inline constexpr int kNodeLabels = 8;     // labels kept per node (largest boxes first)
inline constexpr int kNodeGeometry = 11;
inline constexpr int kObjectGeometry = 8;
// Target cues per node (see TargetCues; all 0 when the policy reads none):
// the target's best name match among the labels seen there or toward it
// (perceived, annotated), the same at the best viewpoint it was seen from,
// its room (or its observer's) is the room W_I names / W_G's room, the share
// of W_I's context names among its labels, agreement with the current step's
// up/down cue, and whether the target's name is matched exactly.
inline constexpr int kCueFeatures = 8;
enum NodeType : int { kStopNode = 0, kVisitedNode = 1, kCurrentNode = 2, kFrontierNode = 3, kNodeTypes = 4 };
enum LabelSource : int { kPerceived = 0, kAnnotated = 1 };

// One label: its first words (0-padded; all 0 = no label), a score (CLIP
// rank score; 1 for annotated names) and where it came from.
struct Label {
  std::array<std::int16_t, kLabelWords> words{};
  float score = 0;
  std::int8_t source = kPerceived;
  bool empty() const { return words[0] == 0; }
};
Label make_label(const std::string& text, const Vocabulary& vocab, double score, LabelSource source);

// W as word ids with segments: [CLS] W_I [SEP] W_G [SEP] W_S, segments 0, 1, 2.
struct Text {
  std::vector<int> ids, segment;
};
// The newest steps of W_S are kept when W is longer than `max_tokens`.
Text encode_instruction(const mic::Instruction& w, const Vocabulary& vocab, int max_tokens);

// What a REVERIE instruction says to look for, read from W the way the
// explorer reads it (mic/reverie/navigation_goal.hpp): the target object
// (W_G's object, else the head noun after W_I's action verb), the room W_I
// names, W_G's room, the other object names of W_I (context) and the newest
// step's cue. Words the model could learn to match too, but only after many
// more updates than a 2-core training makes: given as features, the policy
// starts from the explorer's evidence and learns how to weigh it.
struct TargetCues {
  std::string target;
  std::vector<std::string> named_rooms, likely_rooms, context;
  mic_support::StepCue step;
  static TargetCues read(const mic::Instruction& w, const mic_support::ObjectLexicon& lexicon);
};

// What the policy reads besides W and the perceiver's labels: annotated
// names (null in the `object_names: none` setting), the lexicon the target
// cues are read with (null: no cues, `cues: false`) and DUET's image feature
// files (null: none given; see mic/features/duet_hdf5.hpp).
struct FeatureSources {
  const mic::Annotations* names = nullptr;
  const mic_support::ObjectLexicon* lexicon = nullptr;
  const mic::features::ViewFeatureStore* views = nullptr;
  const mic::features::ObjectFeatureStore* objects = nullptr;
};

// An image feature by reference into a feature store's cached matrix (a
// decision set holds tens of thousands of decisions; copies would not fit):
// row `row`, or the mean of all rows when row < 0 (a visited node's
// panorama, as DUET's global map averages a node's views).
struct ImageRef {
  std::shared_ptr<const mic::features::Matrix> matrix;
  int row = -1;
  bool empty() const { return !matrix; }
  int dim() const { return matrix ? matrix->cols : 0; }
  void write(float* out) const;  // dim() values
};

// The model input of one decision.
struct StepInput {
  std::shared_ptr<const Text> text;  // shared by the decisions of an episode while W is unchanged
  std::string here;                  // the current viewpoint
  int step = 0;                      // Observation::step: moves made so far
  struct Node {
    std::string viewpoint;  // "" for STOP
    Label room;
    std::vector<Label> labels;  // at most kNodeLabels
    std::array<float, kNodeGeometry> geometry{};
    std::array<float, kCueFeatures> cues{};
    ImageRef image;  // with view features: the panorama (visited) or the view toward it (frontier)
    int type = kStopNode;
    bool selectable = true;  // STOP and the frontier
  };
  std::vector<Node> nodes;  // nodes[0] is STOP (a copy of the current node's features)
  struct Object {
    int obj_id = -1;
    Label name;  // empty without annotations
    std::array<float, kObjectGeometry> geometry{};
    float target_match = 0;  // name_match(target, annotated name); 0 without annotations or cues
    ImageRef image;          // with object features: its row; empty when the file lacks the object
  };
  std::vector<Object> objects;  // visible here (Observation::objects)
};

// One episode's graph memory and what was perceived of each node.
class EpisodeState {
 public:
  explicit EpisodeState(FeatureSources sources = {}) : sources_(sources), names_(sources.names), lexicon_(sources.lexicon) {}
  void reset();
  // Records the observation, then builds the input of this decision.
  StepInput observe(const mic::Observation& obs, const mic::Perception& perception, const mic::Instruction& w,
                    const Vocabulary& vocab, int max_text, int max_actions);

 private:
  struct NodeInfo {
    double heading = 0, elevation = 0;  // absolute direction, when last seen as a candidate
    Label room;
    std::vector<Label> labels;
    int seen_step = 0;
    // For the target cues: the label texts (annotated ones flagged) seen
    // here or, for a frontier, toward it from any viewpoint, and the nodes it
    // was seen from.
    std::vector<std::pair<std::string, bool>> texts;
    std::string room_text;
    std::vector<int> observers;
    ImageRef image;
  };
  void add_cues(StepInput& in, const mic::Observation& obs, int here) const;
  std::vector<Label> labels_here(const mic::Observation& obs, const mic::Perception& perception,
                                 const Vocabulary& vocab) const;
  std::vector<Label> labels_toward(const mic::Observation& obs, const mic::Perception& perception, std::size_t cand,
                                   const Vocabulary& vocab) const;
  std::vector<StepInput::Object> objects_here(const mic::Observation& obs, const Vocabulary& vocab) const;

  FeatureSources sources_;
  const mic::Annotations* names_;
  const mic_support::ObjectLexicon* lexicon_;
  TargetCues cues_;  // of text_of_
  mic_support::GraphMemory memory_;
  std::vector<NodeInfo> info_;  // parallel to memory_ nodes
  std::string start_;
  std::shared_ptr<const Text> text_;
  mic::Instruction text_of_;  // the W that text_ encodes
};

// Counts the words a policy can be shown at one decision (W, perceived
// labels and, when `names` is given, the annotated names in view).
void count_words(const mic::Instruction& w, const mic::Observation& obs, const mic::Perception& perception,
                 const mic::Annotations* names, std::map<std::string, int>& counts);

}  // namespace mic_learned
