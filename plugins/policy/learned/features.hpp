// What the learned policy's model reads at one decision, built the same way
// in training and at evaluation: the tokens of W, one token per node of the
// episode's graph memory (DUET's global action space; token 0 is STOP) and
// one token per object visible where the agent stands.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include <torch/torch.h>

#include "mic/navigation/graph_memory.hpp"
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

// Counts the words a policy can be shown (W, perceived labels, object names).
void count_words(const mic::Instruction& w, const mic::Observation& obs, const mic::Perception& perception,
                 std::map<std::string, int>& counts);

inline constexpr int kNodeGeometry = 8;
inline constexpr int kObjectGeometry = 6;
enum NodeType : int { kStopNode = 0, kVisitedNode = 1, kCurrentNode = 2, kFrontierNode = 3, kNodeTypes = 4 };

// The model input of one decision.
struct StepInput {
  std::vector<int> text, segment;  // [CLS] W_I [SEP] W_G [SEP] W_S; segment 0, 1, 2
  struct Node {
    std::string viewpoint;               // "" for STOP
    std::vector<int> room, objects;      // word ids of what was perceived there / toward it
    std::array<float, kNodeGeometry> geometry{};
    int type = kStopNode;
    bool selectable = true;              // STOP and the frontier
  };
  std::vector<Node> nodes;  // nodes[0] is STOP
  struct Object {
    int obj_id = -1;
    std::vector<int> name;
    std::array<float, kObjectGeometry> geometry{};
  };
  std::vector<Object> objects;  // visible here (Observation::objects)
};

// W as word ids: the newest steps of W_S are kept when W is longer than `max_tokens`.
void encode_instruction(const mic::Instruction& w, const Vocabulary& vocab, int max_tokens, StepInput& out);

// One episode's graph memory and what was perceived of each node.
class EpisodeState {
 public:
  void reset();
  // Records the observation, then builds the input of this decision.
  StepInput observe(const mic::Observation& obs, const mic::Perception& perception, const mic::Instruction& w,
                    const Vocabulary& vocab, int max_text);

 private:
  struct NodeInfo {
    double heading = 0, elevation = 0;  // absolute direction, when last seen as a candidate
    std::vector<int> room, objects;
    int seen_step = 0;
  };
  mic_support::GraphMemory memory_;
  std::vector<NodeInfo> info_;  // parallel to memory_ nodes
};

// A batch of decisions as padded tensors.
struct Batch {
  torch::Tensor text, segment, text_pad;                                         // [B, L]
  torch::Tensor room_ids, room_offsets, node_object_ids, node_object_offsets;   // bags over B*N nodes
  torch::Tensor node_geometry, node_type, node_pad, selectable;                 // [B, N, G], [B, N]
  torch::Tensor object_name_ids, object_name_offsets;                           // bags over B*M objects
  torch::Tensor object_geometry, object_pad;                                    // [B, M, G], [B, M]
};
Batch collate(const std::vector<const StepInput*>& steps, const torch::Device& device);

}  // namespace mic_learned
