// The cross-modal transformer: W is encoded by a small transformer; node
// tokens (STOP + the graph memory) attend to themselves and to W (decoder
// layers) and are scored as actions; object tokens visible here attend to W
// and are scored for grounding.
#pragma once

#include <string>

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include "features.hpp"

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
  torch::Tensor actions;  // [B, N]: -inf where not selectable; index 0 is STOP
  torch::Tensor objects;  // [B, M]: -inf on padding
};

class PolicyNetImpl : public torch::nn::Module {
 public:
  explicit PolicyNetImpl(const ModelConfig& config);
  Scores forward(const Batch& batch);
  const ModelConfig& config() const { return config_; }
  torch::Tensor word_table() { return words->weight; }

 private:
  torch::Tensor bag(const torch::Tensor& ids, const torch::Tensor& offsets, int64_t B, int64_t N);

  ModelConfig config_;
  torch::nn::Embedding words{nullptr}, positions{nullptr}, segments{nullptr}, node_types{nullptr};
  torch::nn::Linear word_proj{nullptr}, room_proj{nullptr}, node_object_proj{nullptr}, node_geometry_proj{nullptr};
  torch::nn::Linear object_name_proj{nullptr}, object_geometry_proj{nullptr};
  torch::nn::LayerNorm text_norm{nullptr}, node_norm{nullptr}, object_norm{nullptr};
  torch::nn::TransformerEncoder text_encoder{nullptr};
  torch::nn::TransformerDecoder cross{nullptr};
  torch::nn::MultiheadAttention object_attention{nullptr};
  torch::nn::Sequential action_head{nullptr}, object_head{nullptr};
};
TORCH_MODULE(PolicyNet);

}  // namespace mic_learned
