#include "model.hpp"

#include <cmath>
#include <limits>

#include "mic/base/io.hpp"

namespace mic_learned {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

nlohmann::json ModelConfig::to_json() const {
  return {{"vocab_size", vocab_size}, {"word_dim", word_dim}, {"d_model", d_model},   {"heads", heads},
          {"text_layers", text_layers}, {"layers", layers},   {"dropout", dropout},   {"max_text", max_text},
          {"oov_buckets", oov_buckets}, {"train_words", train_words}, {"cues", cues},
          {"view_dim", view_dim}, {"object_dim", object_dim}};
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
  c.train_words = j.value("train_words", true);  // models saved before the option trained them
  c.cues = j.value("cues", false);               // and had no cues
  c.view_dim = j.value("view_dim", 0);
  c.object_dim = j.value("object_dim", 0);
  return c;
}

PolicyNetImpl::PolicyNetImpl(const ModelConfig& c) : config_(c) {
  const int64_t d = c.d_model, dw = c.word_dim;
  words = register_module("words", nn::Embedding(nn::EmbeddingOptions(c.vocab_size, dw).padding_idx(0)));
  word_gate = register_module("word_gate", nn::Embedding(c.vocab_size, 1));
  positions = register_module("positions", nn::Embedding(c.max_text + 1, d));
  segments = register_module("segments", nn::Embedding(3, d));
  node_types = register_module("node_types", nn::Embedding(kNodeTypes, d));
  word_proj = register_module("word_proj", nn::Linear(dw, d));
  label_proj = register_module("label_proj", nn::Linear(dw, d));
  label_query = register_module("label_query", nn::Linear(dw, d));
  label_feat_proj = register_module("label_feat_proj", nn::Linear(2 + kMatchFeatures, d));
  pool_score = register_module("pool_score", nn::Linear(d, 1));
  node_geometry_proj = register_module("node_geometry_proj", nn::Linear(kNodeGeometry, d));
  node_match_proj = register_module("node_match_proj", nn::Linear(2 * kMatchFeatures, d));
  object_geometry_proj = register_module("object_geometry_proj", nn::Linear(kObjectGeometry, d));
  if (c.cues) {
    node_cue_proj = register_module("node_cue_proj", nn::Linear(kCueFeatures, d));
    move_cue = register_module("move_cue", nn::Linear(kCueFeatures + kNodeGeometry, 1));
    stop_cue = register_module("stop_cue", nn::Linear(kCueFeatures + kNodeGeometry, 1));
    object_cue = register_module("object_cue", nn::Linear(1, 1));
  }
  if (c.view_dim > 0) node_image_proj = register_module("node_image_proj", nn::Linear(c.view_dim, d));
  if (c.object_dim > 0) object_image_proj = register_module("object_image_proj", nn::Linear(c.object_dim, d));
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
  torch::NoGradGuard no_grad;
  word_gate->weight.fill_(2.0);  // every word counts at first (sigmoid(2) = 0.88); training learns which do not
  words->weight.requires_grad_(c.train_words);
}

namespace {
// A batch's image features for a model of width `dim`: a batch without any
// (every row empty) is all zeros; another width is a model/file mismatch.
torch::Tensor image_input(const torch::Tensor& x, int dim, const char* what) {
  if (x.size(2) == dim) return x;
  if (x.size(2) == 0) return torch::zeros({x.size(0), x.size(1), dim}, x.options());
  throw std::runtime_error(std::string("learned: the ") + what + " features are " + std::to_string(x.size(2)) +
                           " wide but the model was trained on " + std::to_string(dim) +
                           " (another feature file or image_feat_size?)");
}
}  // namespace

PolicyNetImpl::TextState PolicyNetImpl::encode_text(const Batch& b) {
  // Each distinct text once ([T, L]), then spread to the decisions ([B, L]).
  const int64_t L = b.text.size(1);
  torch::Tensor raw = words(b.text);  // [T, L, dw]
  torch::Tensor pos = torch::arange(L, b.text.options()).clamp_max(config_.max_text).unsqueeze(0);
  torch::Tensor x = text_norm(word_proj(raw) + positions(pos) + segments(b.segment));
  torch::Tensor hidden = text_encoder->forward(x.transpose(0, 1), torch::Tensor(), b.text_pad).transpose(0, 1);
  torch::Tensor unit = F::normalize(raw, F::NormalizeFuncOptions().dim(-1));
  torch::Tensor gate = torch::sigmoid(word_gate(b.text)).squeeze(-1);
  torch::Tensor special = (b.text == Vocabulary::kCls).logical_or(b.text == Vocabulary::kSep).logical_or(b.text_pad);
  auto rows = [&](const torch::Tensor& t) { return t.index_select(0, b.text_row); };
  TextState t;
  t.hidden = rows(hidden);
  t.unit = rows(unit);
  t.gate = rows(gate);
  t.segment = rows(b.segment.masked_fill(special, -1));
  t.pad = rows(b.text_pad);
  return t;
}

PolicyNetImpl::LabelState PolicyNetImpl::encode_labels(const torch::Tensor& table) {
  torch::Tensor vec = F::embedding_bag(table, words->weight,
                                       F::EmbeddingBagFuncOptions().mode(torch::kMean).padding_idx(Vocabulary::kPad));
  return {F::normalize(vec, F::NormalizeFuncOptions().dim(-1)), label_proj(vec), label_query(vec)};
}

std::pair<torch::Tensor, torch::Tensor> PolicyNetImpl::labels(const torch::Tensor& index, const torch::Tensor& feats,
                                                              const TextState& text, const LabelState& table) {
  const int64_t B = index.size(0), X = index.size(1);
  auto rows = [&](const torch::Tensor& t) { return t.index_select(0, index.reshape({-1})).view({B, X, -1}); };
  torch::Tensor cos;  // [B, X, L]
  if (config_.train_words) {
    cos = torch::bmm(rows(table.unit), text.unit.transpose(1, 2));
  } else {
    torch::NoGradGuard constant;  // fixed word vectors: no backward through the largest product of the model
    cos = torch::bmm(rows(table.unit), text.unit.transpose(1, 2));
  }
  cos = cos * text.gate.unsqueeze(1);
  std::vector<torch::Tensor> match;
  for (int64_t s = 0; s < 3; ++s) {
    torch::Tensor outside = (text.segment != s).unsqueeze(1);  // [B, 1, L]
    torch::Tensor best = cos.masked_fill(outside, -2.0).amax(-1);
    match.push_back(torch::where(best < -1.5, torch::zeros_like(best), best));  // 0 when the segment is empty
  }
  torch::Tensor att = torch::bmm(rows(table.query), text.hidden.transpose(1, 2)) / std::sqrt(double(config_.d_model));
  match.push_back(att.masked_fill(text.pad.unsqueeze(1), -1e4).amax(-1));
  torch::Tensor m = torch::stack(match, -1);  // [B, X, kMatchFeatures]
  return {rows(table.token) + label_feat_proj(torch::cat({feats, m}, -1)), m};
}

torch::Tensor PolicyNetImpl::node_tokens(const Batch& b, const TextState& text, const LabelState& table) {
  const int64_t B = b.node_type.size(0), N = b.node_type.size(1), R = b.label_pad.size(1);
  auto [tokens, match] = labels(b.label_index, b.label_feats, text, table);  // [B, R, d], [B, R, kMatchFeatures]
  // Attention pooling of each node's labels (a softmax over the labels it owns), and their best matches.
  torch::Tensor owns = (b.label_owner.unsqueeze(1) == torch::arange(N, b.label_owner.options()).view({1, N, 1}))
                           .logical_and(b.label_pad.logical_not().unsqueeze(1));  // [B, N, R]
  torch::Tensor score = pool_score(tokens).squeeze(-1).unsqueeze(1).expand({B, N, R}).masked_fill(owns.logical_not(), -1e9);
  torch::Tensor weight = torch::softmax(score, -1) * owns.to(torch::kFloat);  // rows without labels: all 0
  torch::Tensor pooled = torch::bmm(weight, tokens);  // [B, N, d]
  torch::Tensor best = match.unsqueeze(1).masked_fill(owns.logical_not().unsqueeze(-1), -1e9).amax(2);  // [B, N, F]
  best = torch::where(best < -1e8, torch::zeros_like(best), best);  // a node without labels
  auto [room, room_match] = labels(b.room_index, b.room_feats, text, table);
  torch::Tensor has_room = b.room_pad.logical_not().unsqueeze(-1).to(torch::kFloat);
  torch::Tensor out = node_types(b.node_type) + node_geometry_proj(b.node_geometry) + pooled + room * has_room +
                      node_match_proj(torch::cat({best, room_match * has_room}, -1));
  if (config_.cues) out = out + node_cue_proj(b.node_cues);
  if (config_.view_dim > 0) out = out + node_image_proj(image_input(b.node_image, config_.view_dim, "view"));
  return out;
}

Scores PolicyNetImpl::forward(const Batch& b) {
  const float neg_inf = -std::numeric_limits<float>::infinity();
  const TextState text = encode_text(b);
  const LabelState table = encode_labels(b.label_table);
  torch::Tensor memory = text.hidden.transpose(0, 1);  // [L, B, d]
  torch::Tensor nodes = node_norm(node_tokens(b, text, table)).transpose(0, 1);
  nodes = cross->forward(nodes, memory, torch::Tensor(), torch::Tensor(), b.node_pad, text.pad).transpose(0, 1);
  Scores out;
  torch::Tensor actions = action_head->forward(nodes).squeeze(-1);  // [B, N]
  if (config_.cues) {  // an explorer-like linear score of cues and geometry (distances, depth); STOP has its own
    torch::Tensor is_stop = torch::zeros_like(actions, torch::dtype(torch::kBool));
    is_stop.select(1, 0).fill_(true);
    torch::Tensor x = torch::cat({b.node_cues, b.node_geometry}, -1);
    actions = actions + torch::where(is_stop.unsqueeze(-1), stop_cue(x), move_cue(x)).squeeze(-1);
  }
  out.actions = actions.masked_fill(b.selectable.logical_not(), neg_inf);
  const int64_t d = nodes.size(2);
  torch::Tensor current = nodes.gather(1, b.current.view({-1, 1, 1}).expand({-1, 1, d})).squeeze(1);
  out.progress = progress_head->forward(current).squeeze(-1);

  auto [names, name_match] = labels(b.object_index, b.object_feats, text, table);
  torch::Tensor has_name = b.object_name_pad.logical_not().unsqueeze(-1).to(torch::kFloat);
  torch::Tensor object_in = object_geometry_proj(b.object_geometry) + names * has_name;
  if (config_.object_dim > 0)
    object_in = object_in + object_image_proj(image_input(b.object_image, config_.object_dim, "object"));
  torch::Tensor objects = object_norm(object_in).transpose(0, 1);
  torch::Tensor attended = std::get<0>(object_attention->forward(objects, memory, memory, text.pad, false));
  torch::Tensor state = nodes.select(1, 0).unsqueeze(0).expand_as(objects);  // STOP's token: where the agent is
  torch::Tensor scored = object_head->forward(torch::cat({objects + attended, state}, -1));
  torch::Tensor objects_scored = scored.squeeze(-1).transpose(0, 1);  // [B, M]
  if (config_.cues) objects_scored = objects_scored + object_cue(b.object_target_match.unsqueeze(-1)).squeeze(-1);
  out.objects = objects_scored.masked_fill(b.object_pad, neg_inf);
  return out;
}

}  // namespace mic_learned
