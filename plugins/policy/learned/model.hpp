// The cross-modal graph transformer (DUET's global branch, without images):
// W is encoded by a small transformer; node tokens (STOP + the graph memory)
// are the mean word vectors of their labels and room, their match features
// with W (batch.hpp) and their geometry; they attend to each other and to W
// and are scored as actions. Object tokens visible here (name words, match,
// geometry) attend to W and are scored for grounding; a progress head
// regresses the distance to the goal from the current node (an auxiliary).
#pragma once

#include <string>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "batch.hpp"

namespace mic_learned {

struct ModelConfig {
  int vocab_size = 0;
  int word_dim = 300;  // GloVe's width, so GloVe can initialise the words
  int d_model = 128;
  int heads = 4;
  int text_layers = 1;
  int layers = 2;  // cross-modal (node) layers
  double dropout = 0.1;
  int max_text = 96;
  int oov_buckets = 64;

  nlohmann::json to_json() const;
  static ModelConfig from_json(const nlohmann::json& j, const std::string& file);
};

struct Scores {
  torch::Tensor actions;   // [B, N]: -inf where not selectable; index 0 is STOP
  torch::Tensor objects;   // [B, M]: -inf on padding
  torch::Tensor progress;  // [B]: predicted distance to the goal / 10 m at the current node
};

class PolicyNetImpl : public torch::nn::Module {
 public:
  explicit PolicyNetImpl(const ModelConfig& config);
  Scores forward(const Batch& batch);
  const ModelConfig& config() const { return config_; }
  torch::Tensor word_table() { return words->weight; }
  // Copies the word vectors as they are now (GloVe-initialised) into the
  // frozen vectors that the match features use; saved with the model.
  void freeze_match_vectors();
  MatchTable match_table() const;

 private:
  torch::Tensor bag(const torch::Tensor& ids, const torch::Tensor& offsets, int64_t B, int64_t N);

  ModelConfig config_;
  torch::Tensor match_words;  // buffer [V, word_dim]
  torch::nn::Embedding words{nullptr}, positions{nullptr}, segments{nullptr}, node_types{nullptr};
  torch::nn::Linear word_proj{nullptr}, label_proj{nullptr}, room_proj{nullptr}, name_proj{nullptr};
  torch::nn::Linear node_match_proj{nullptr}, node_geometry_proj{nullptr};
  torch::nn::Linear object_match_proj{nullptr}, object_geometry_proj{nullptr};
  torch::nn::LayerNorm text_norm{nullptr}, node_norm{nullptr}, object_norm{nullptr};
  torch::nn::TransformerEncoder text_encoder{nullptr};
  torch::nn::TransformerDecoder cross{nullptr};
  torch::nn::MultiheadAttention object_attention{nullptr};
  torch::nn::Sequential action_head{nullptr}, object_head{nullptr}, progress_head{nullptr};
};
TORCH_MODULE(PolicyNet);

}  // namespace mic_learned
