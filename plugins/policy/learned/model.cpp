#include "model.hpp"

#include <limits>

#include "mic/base/io.hpp"

namespace mic_learned {

namespace nn = torch::nn;

nlohmann::json ModelConfig::to_json() const {
  return {{"vocab_size", vocab_size}, {"word_dim", word_dim}, {"d_model", d_model},   {"heads", heads},
          {"text_layers", text_layers}, {"layers", layers},   {"dropout", dropout},   {"max_text", max_text},
          {"oov_buckets", oov_buckets}};
}

ModelConfig ModelConfig::from_json(const nlohmann::json& j, const std::string& file) {
  ModelConfig c;
  auto get_int = [&](const char* key, int& out) {
    if (!j.contains(key) || !j.at(key).is_number_integer())
      throw mic::base::InputError(file, std::string("model.") + key, "missing; expected an integer");
    out = j.at(key).get<int>();
  };
  get_int("vocab_size", c.vocab_size);
  get_int("word_dim", c.word_dim);
  get_int("d_model", c.d_model);
  get_int("heads", c.heads);
  get_int("text_layers", c.text_layers);
  get_int("layers", c.layers);
  get_int("max_text", c.max_text);
  get_int("oov_buckets", c.oov_buckets);
  if (!j.contains("dropout") || !j.at("dropout").is_number())
    throw mic::base::InputError(file, "model.dropout", "missing; expected a number");
  c.dropout = j.at("dropout").get<double>();
  return c;
}

PolicyNetImpl::PolicyNetImpl(const ModelConfig& c) : config_(c) {
  const int64_t d = c.d_model;
  words = register_module("words", nn::Embedding(nn::EmbeddingOptions(c.vocab_size, c.word_dim).padding_idx(0)));
  positions = register_module("positions", nn::Embedding(c.max_text + 1, d));
  segments = register_module("segments", nn::Embedding(3, d));
  node_types = register_module("node_types", nn::Embedding(kNodeTypes, d));
  word_proj = register_module("word_proj", nn::Linear(c.word_dim, d));
  room_proj = register_module("room_proj", nn::Linear(c.word_dim, d));
  node_object_proj = register_module("node_object_proj", nn::Linear(c.word_dim, d));
  node_geometry_proj = register_module("node_geometry_proj", nn::Linear(kNodeGeometry, d));
  object_name_proj = register_module("object_name_proj", nn::Linear(c.word_dim, d));
  object_geometry_proj = register_module("object_geometry_proj", nn::Linear(kObjectGeometry, d));
  text_norm = register_module("text_norm", nn::LayerNorm(nn::LayerNormOptions({d})));
  node_norm = register_module("node_norm", nn::LayerNorm(nn::LayerNormOptions({d})));
  object_norm = register_module("object_norm", nn::LayerNorm(nn::LayerNormOptions({d})));
  text_encoder = register_module(
      "text_encoder",
      nn::TransformerEncoder(nn::TransformerEncoderOptions(
          nn::TransformerEncoderLayerOptions(d, c.heads).dim_feedforward(2 * d).dropout(c.dropout), c.text_layers)));
  cross = register_module(
      "cross", nn::TransformerDecoder(nn::TransformerDecoderOptions(
                   nn::TransformerDecoderLayerOptions(d, c.heads).dim_feedforward(2 * d).dropout(c.dropout), c.layers)));
  object_attention = register_module(
      "object_attention", nn::MultiheadAttention(nn::MultiheadAttentionOptions(d, c.heads).dropout(c.dropout)));
  action_head = register_module("action_head", nn::Sequential(nn::Linear(d, d), nn::ReLU(), nn::Linear(d, 1)));
  object_head = register_module("object_head", nn::Sequential(nn::Linear(d, d), nn::ReLU(), nn::Linear(d, 1)));
}

// Mean word vector of each bag, reshaped to [B, N, word_dim]; empty bags are zeros.
torch::Tensor PolicyNetImpl::bag(const torch::Tensor& ids, const torch::Tensor& offsets, int64_t B, int64_t N) {
  namespace F = torch::nn::functional;
  torch::Tensor out = F::embedding_bag(ids, words->weight, F::EmbeddingBagFuncOptions().offsets(offsets).mode(torch::kMean));
  return out.view({B, N, -1});
}

Scores PolicyNetImpl::forward(const Batch& b) {
  const int64_t B = b.text.size(0), L = b.text.size(1), N = b.node_type.size(1), M = b.object_pad.size(1);
  const float neg_inf = -std::numeric_limits<float>::infinity();
  // Text: words + position + segment (W_I / W_G / W_S), then self-attention.
  torch::Tensor pos = torch::arange(L, b.text.options()).clamp_max(config_.max_text).unsqueeze(0);
  torch::Tensor text = word_proj(words(b.text)) + positions(pos) + segments(b.segment);
  text = text_encoder->forward(text_norm(text).transpose(0, 1), torch::Tensor(), b.text_pad);  // [L, B, d]

  torch::Tensor nodes = room_proj(bag(b.room_ids, b.room_offsets, B, N)) +
                        node_object_proj(bag(b.node_object_ids, b.node_object_offsets, B, N)) +
                        node_geometry_proj(b.node_geometry) + node_types(b.node_type);
  nodes = cross->forward(node_norm(nodes).transpose(0, 1), text, torch::Tensor(), torch::Tensor(), b.node_pad, b.text_pad);  // [N, B, d]
  torch::Tensor actions = action_head->forward(nodes).squeeze(-1).transpose(0, 1).masked_fill(b.selectable.logical_not(), neg_inf);

  torch::Tensor objects = object_name_proj(bag(b.object_name_ids, b.object_name_offsets, B, M)) +
                          object_geometry_proj(b.object_geometry);
  objects = object_norm(objects).transpose(0, 1);  // [M, B, d]
  torch::Tensor attended = std::get<0>(object_attention->forward(objects, text, text, b.text_pad, false));
  torch::Tensor object_scores = object_head->forward(objects + attended).squeeze(-1).transpose(0, 1).masked_fill(b.object_pad, neg_inf);
  return {actions, object_scores};
}

}  // namespace mic_learned
