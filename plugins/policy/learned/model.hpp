// The cross-modal graph transformer (DUET's global branch, without images):
// W is encoded by a small transformer; each label (a perceived or annotated
// object or room name) is matched against W's words (cosine of word vectors
// per segment W_I / W_G / W_S, and a learned attention score), node tokens
// (STOP + the graph memory) pool their labels by those matches, attend to
// each other and to W, and are scored as actions; object tokens visible here
// are matched the same way and scored for grounding; a progress head
// regresses the distance to the goal from the current node (an auxiliary).
#pragma once

#include <string>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "mic/learned_inputs/batch.hpp"

namespace mic_learned {

struct ModelConfig {
  int vocab_size = 0;
  int word_dim = 300;  // GloVe's width, so GloVe can initialise the words
  int d_model = 128;
  int heads = 4;
  int text_layers = 1;
  int layers = 2;  // cross-modal (node) layers
  double dropout = 0.1;
  // false: the word vectors (GloVe) stay fixed, so the label-to-W cosines
  // are constants and cost no backward pass (the word gates still learn).
  bool train_words = false;
  int max_text = 96;
  int oov_buckets = 64;
  // Target cues (features.hpp TargetCues) enter the node tokens and, through
  // linear terms, the action and grounding logits directly, so that a few
  // hundred updates suffice to weigh them.
  bool cues = true;
  // Widths of DUET's view and object features (0: the files are not read).
  int view_dim = 0, object_dim = 0;

  nlohmann::json to_json() const;
  static ModelConfig from_json(const nlohmann::json& j, const std::string& file);
};

struct Scores {
  torch::Tensor actions;   // [B, N]: -inf where not selectable; index 0 is STOP
  torch::Tensor objects;   // [B, M]: -inf on padding
  torch::Tensor progress;  // [B]: predicted distance to the goal / 10 m at the current node
};

inline constexpr int kMatchFeatures = 4;  // cosine max over W_I, W_G, W_S; learned attention max

class PolicyNetImpl : public torch::nn::Module {
 public:
  explicit PolicyNetImpl(const ModelConfig& config);
  Scores forward(const Batch& batch);
  const ModelConfig& config() const { return config_; }
  torch::Tensor word_table() { return words->weight; }

 private:
  struct TextState {
    torch::Tensor hidden;   // [B, L, d]
    torch::Tensor unit;     // [B, L, word_dim]: unit word vectors, 0 on padding
    torch::Tensor gate;     // [B, L]: how much each word of W counts in a match (learned per word)
    torch::Tensor segment;  // [B, L]: 0/1/2 for words, -1 for [CLS]/[SEP]/padding
    torch::Tensor pad;      // [B, L]
  };
  // The batch's distinct labels, projected once.
  struct LabelState {
    torch::Tensor unit;   // [U, word_dim]: unit mean word vectors
    torch::Tensor token;  // [U, d]
    torch::Tensor query;  // [U, d]
  };
  TextState encode_text(const Batch& b);
  LabelState encode_labels(const torch::Tensor& table);
  // Label tokens [B, X, d] and their match features [B, X, kMatchFeatures]
  // for labels `index` [B, X] of the table with features `feats` [B, X, 2].
  std::pair<torch::Tensor, torch::Tensor> labels(const torch::Tensor& index, const torch::Tensor& feats,
                                                 const TextState& text, const LabelState& table);
  torch::Tensor node_tokens(const Batch& b, const TextState& text, const LabelState& table);

  ModelConfig config_;
  torch::nn::Embedding words{nullptr}, word_gate{nullptr}, positions{nullptr}, segments{nullptr}, node_types{nullptr};
  torch::nn::Linear word_proj{nullptr}, label_proj{nullptr}, label_query{nullptr}, label_feat_proj{nullptr};
  torch::nn::Linear pool_score{nullptr}, node_geometry_proj{nullptr}, node_match_proj{nullptr};
  torch::nn::Linear object_geometry_proj{nullptr};
  torch::nn::Linear node_cue_proj{nullptr}, move_cue{nullptr}, stop_cue{nullptr}, object_cue{nullptr};
  torch::nn::Linear node_image_proj{nullptr}, object_image_proj{nullptr};
  torch::nn::LayerNorm text_norm{nullptr}, node_norm{nullptr}, object_norm{nullptr};
  torch::nn::TransformerEncoder text_encoder{nullptr};
  torch::nn::TransformerDecoder cross{nullptr};
  torch::nn::MultiheadAttention object_attention{nullptr};
  torch::nn::Sequential action_head{nullptr}, object_head{nullptr}, progress_head{nullptr};
};
TORCH_MODULE(PolicyNet);

}  // namespace mic_learned
