#include "model.hpp"

#include <limits>

#include "mic_support/files.hpp"

namespace mic_learned {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

nlohmann::json ModelConfig::to_json() const {
  return {{"vocab_size", vocab_size}, {"word_dim", word_dim}, {"d_model", d_model},   {"heads", heads},
          {"text_layers", text_layers}, {"layers", layers},   {"dropout", dropout},   {"max_text", max_text},
          {"oov_buckets", oov_buckets}};
}

ModelConfig ModelConfig::from_json(const nlohmann::json& j, const std::string& file) {
  ModelConfig c;
  auto get_int = [&](const char* key, int& out) {
    if (!j.contains(key) || !j.at(key).is_number_integer())
      throw mic_support::FileError(file, std::string("model.") + key, "missing; expected an integer");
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
    throw mic_support::FileError(file, "model.dropout", "missing; expected a number");
  c.dropout = j.at("dropout").get<double>();
  return c;
}

PolicyNetImpl::PolicyNetImpl(const ModelConfig& c) : config_(c) {
  const int64_t d = c.d_model, dw = c.word_dim;
  words = register_module("words", nn::Embedding(nn::EmbeddingOptions(c.vocab_size, dw).padding_idx(0)));
  match_words = register_buffer("match_words", torch::zeros({c.vocab_size, dw}));
  positions = register_module("positions", nn::Embedding(c.max_text + 1, d));
  segments = register_module("segments", nn::Embedding(3, d));
  node_types = register_module("node_types", nn::Embedding(kNodeTypes, d));
  word_proj = register_module("word_proj", nn::Linear(dw, d));
  label_proj = register_module("label_proj", nn::Linear(dw, d));
  room_proj = register_module("room_proj", nn::Linear(dw, d));
  name_proj = register_module("name_proj", nn::Linear(dw, d));
  node_match_proj = register_module("node_match_proj", nn::Linear(kNodeMatch, d));
  node_geometry_proj = register_module("node_geometry_proj", nn::Linear(kNodeGeometry, d));
  object_match_proj = register_module("object_match_proj", nn::Linear(kObjectMatch, d));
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
  object_head = register_module("object_head", nn::Sequential(nn::Linear(2 * d, d), nn::ReLU(), nn::Linear(d, 1)));
  progress_head = register_module("progress_head", nn::Sequential(nn::Linear(d, d), nn::ReLU(), nn::Linear(d, 1)));
  freeze_match_vectors();
}

void PolicyNetImpl::freeze_match_vectors() {
  torch::NoGradGuard no_grad;
  match_words.copy_(words->weight);
}

MatchTable PolicyNetImpl::match_table() const {
  torch::NoGradGuard no_grad;
  torch::Tensor unit = F::normalize(match_words.to(torch::kCPU), F::NormalizeFuncOptions().dim(-1));
  return {torch::mm(unit, unit.t()).contiguous()};
}

// Mean word vector of each bag, as [B, N, word_dim]; empty bags are zeros.
torch::Tensor PolicyNetImpl::bag(const torch::Tensor& ids, const torch::Tensor& offsets, int64_t B, int64_t N) {
  return F::embedding_bag(ids, words->weight, F::EmbeddingBagFuncOptions().offsets(offsets).mode(torch::kMean))
      .view({B, N, -1});
}

Scores PolicyNetImpl::forward(const Batch& b) {
  const float neg_inf = -std::numeric_limits<float>::infinity();
  const int64_t B = b.text.size(0), L = b.text.size(1), N = b.node_type.size(1), M = b.object_pad.size(1);
  torch::Tensor pos = torch::arange(L, b.text.options()).clamp_max(config_.max_text).unsqueeze(0);
  torch::Tensor text = text_norm(word_proj(words(b.text)) + positions(pos) + segments(b.segment));
  torch::Tensor memory = text_encoder->forward(text.transpose(0, 1), torch::Tensor(), b.text_pad);  // [L, B, d]

  torch::Tensor nodes = node_types(b.node_type) + node_geometry_proj(b.node_geometry) +
                        label_proj(bag(b.label_ids, b.label_offsets, B, N)) +
                        room_proj(bag(b.room_ids, b.room_offsets, B, N)) + node_match_proj(b.node_match);
  nodes = cross->forward(node_norm(nodes).transpose(0, 1), memory, torch::Tensor(), torch::Tensor(), b.node_pad, b.text_pad)
              .transpose(0, 1);  // [B, N, d]
  Scores out;
  out.actions = action_head->forward(nodes).squeeze(-1).masked_fill(b.selectable.logical_not(), neg_inf);
  const int64_t d = nodes.size(2);
  torch::Tensor current = nodes.gather(1, b.current.view({-1, 1, 1}).expand({-1, 1, d})).squeeze(1);
  out.progress = progress_head->forward(current).squeeze(-1);

  torch::Tensor objects = object_geometry_proj(b.object_geometry) + name_proj(bag(b.name_ids, b.name_offsets, B, M)) +
                          object_match_proj(b.object_match);
  objects = object_norm(objects).transpose(0, 1);  // [M, B, d]
  torch::Tensor attended = std::get<0>(object_attention->forward(objects, memory, memory, b.text_pad, false));
  torch::Tensor state = nodes.select(1, 0).unsqueeze(0).expand_as(objects);  // STOP's token: where the agent is
  torch::Tensor scored = object_head->forward(torch::cat({objects + attended, state}, -1));
  out.objects = scored.squeeze(-1).transpose(0, 1).masked_fill(b.object_pad, neg_inf);
  return out;
}

}  // namespace mic_learned
