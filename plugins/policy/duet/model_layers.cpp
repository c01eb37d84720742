#include "model_layers.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace mic_duet {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

torch::Tensor extend_neg_masks(const torch::Tensor& masks) {
  return (1.0 - masks.unsqueeze(1).unsqueeze(2).to(torch::kFloat)) * -10000.0;
}

torch::Tensor gen_seq_masks(const torch::Tensor& lens) {
  const int64_t max_len = lens.numel() == 0 ? 0 : lens.max().item<int64_t>();
  return torch::arange(max_len, lens.options()).unsqueeze(0) < lens.unsqueeze(1);
}

nn::LayerNorm bert_layer_norm(int64_t size, double eps) {
  return nn::LayerNorm(nn::LayerNormOptions({size}).eps(eps));
}

static torch::Tensor activation(const torch::Tensor& x, bool gelu) {
  return gelu ? torch::gelu(x) : torch::relu(x);
}

static bool is_gelu(const DuetConfig& c) {
  if (c.hidden_act != "gelu" && c.hidden_act != "relu")
    throw std::invalid_argument("duet: hidden_act must be gelu or relu, not " + c.hidden_act);
  return c.hidden_act == "gelu";
}

BertEmbeddingsImpl::BertEmbeddingsImpl(const DuetConfig& c) {
  word_embeddings = register_module(
      "word_embeddings", nn::Embedding(nn::EmbeddingOptions(c.vocab_size, c.hidden_size).padding_idx(0)));
  position_embeddings = register_module("position_embeddings", nn::Embedding(c.max_position_embeddings, c.hidden_size));
  token_type_embeddings = register_module("token_type_embeddings", nn::Embedding(c.type_vocab_size, c.hidden_size));
  LayerNorm = register_module("LayerNorm", bert_layer_norm(c.hidden_size, c.layer_norm_eps));
  dropout = register_module("dropout", nn::Dropout(c.hidden_dropout_prob));
}

torch::Tensor BertEmbeddingsImpl::forward(const torch::Tensor& input_ids, const torch::Tensor& token_type_ids) {
  const auto positions = torch::arange(input_ids.size(1), input_ids.options()).unsqueeze(0);
  auto x = word_embeddings(input_ids) + position_embeddings(positions) + token_type_embeddings(token_type_ids);
  return dropout(LayerNorm(x));
}

BertAttentionHeadsImpl::BertAttentionHeadsImpl(const DuetConfig& c) : heads(c.num_attention_heads) {
  if (c.hidden_size % c.num_attention_heads != 0)
    throw std::invalid_argument("duet: hidden_size " + std::to_string(c.hidden_size) +
                                " is not a multiple of num_attention_heads " + std::to_string(c.num_attention_heads));
  query = register_module("query", nn::Linear(c.hidden_size, c.hidden_size));
  key = register_module("key", nn::Linear(c.hidden_size, c.hidden_size));
  value = register_module("value", nn::Linear(c.hidden_size, c.hidden_size));
  dropout = register_module("dropout", nn::Dropout(c.attention_probs_dropout_prob));
}

// B x L x H -> B x heads x L x H/heads
static torch::Tensor split_heads(const torch::Tensor& x, int64_t heads) {
  return x.view({x.size(0), x.size(1), heads, x.size(2) / heads}).permute({0, 2, 1, 3});
}
static torch::Tensor merge_heads(const torch::Tensor& x) {
  const auto y = x.permute({0, 2, 1, 3}).contiguous();
  return y.view({y.size(0), y.size(1), y.size(2) * y.size(3)});
}

torch::Tensor BertAttentionHeadsImpl::forward(const torch::Tensor& hidden, const torch::Tensor& context,
                                              const torch::Tensor& mask) {
  const auto [k, v] = key_values(context);
  return attend(hidden, k, v, mask);
}

std::pair<torch::Tensor, torch::Tensor> BertAttentionHeadsImpl::key_values(const torch::Tensor& context) {
  return {split_heads(key(context), heads), split_heads(value(context), heads)};
}

torch::Tensor BertAttentionHeadsImpl::attend(const torch::Tensor& hidden, const torch::Tensor& k, const torch::Tensor& v,
                                             const torch::Tensor& mask) {
  const auto q = split_heads(query(hidden), heads);
  auto scores = torch::matmul(q, k.transpose(-1, -2)) / std::sqrt(static_cast<double>(q.size(-1)));
  if (mask.defined()) scores = scores + mask;
  const auto probs = dropout(torch::softmax(scores, -1));
  return merge_heads(torch::matmul(probs, v));
}

BertResidualOutputImpl::BertResidualOutputImpl(const DuetConfig& c, int64_t in_size) {
  dense = register_module("dense", nn::Linear(in_size, c.hidden_size));
  LayerNorm = register_module("LayerNorm", bert_layer_norm(c.hidden_size, c.layer_norm_eps));
  dropout = register_module("dropout", nn::Dropout(c.hidden_dropout_prob));
}

torch::Tensor BertResidualOutputImpl::forward(const torch::Tensor& x, const torch::Tensor& residual) {
  return LayerNorm(dropout(dense(x)) + residual);
}

BertAttentionImpl::BertAttentionImpl(const DuetConfig& c, const char* heads_name) {
  heads = register_module(heads_name, BertAttentionHeads(c));
  output = register_module("output", BertResidualOutput(c, c.hidden_size));
}

torch::Tensor BertAttentionImpl::forward(const torch::Tensor& x, const torch::Tensor& context,
                                         const torch::Tensor& mask) {
  return output(heads(x, context, mask), x);
}

torch::Tensor BertAttentionImpl::forward_cached(const torch::Tensor& x,
                                                const std::pair<torch::Tensor, torch::Tensor>& context_kv,
                                                const torch::Tensor& mask) {
  return output(heads->attend(x, context_kv.first, context_kv.second, mask), x);
}

BertIntermediateImpl::BertIntermediateImpl(const DuetConfig& c) : gelu(is_gelu(c)) {
  dense = register_module("dense", nn::Linear(c.hidden_size, c.intermediate_size));
}

torch::Tensor BertIntermediateImpl::forward(const torch::Tensor& x) {
  const auto h = dense(x);
  // vilmodel.py's own gelu formula (the same function as torch's, rounded the same way).
  return gelu ? h * 0.5 * (1.0 + torch::erf(h / std::sqrt(2.0))) : torch::relu(h);
}

BertLayerImpl::BertLayerImpl(const DuetConfig& c) {
  attention = register_module("attention", BertAttention(c, "self"));
  intermediate = register_module("intermediate", BertIntermediate(c));
  output = register_module("output", BertResidualOutput(c, c.intermediate_size));
}

torch::Tensor BertLayerImpl::forward(const torch::Tensor& x, const torch::Tensor& mask) {
  const auto attended = attention(x, x, mask);
  return output(intermediate(attended), attended);
}

LanguageEncoderImpl::LanguageEncoderImpl(const DuetConfig& c) : update_lang_bert(!c.fix_lang_embedding) {
  layer = register_module("layer", nn::ModuleList());
  for (int i = 0; i < c.num_l_layers; ++i) layer->push_back(BertLayer(c));
  if (!update_lang_bert)
    for (auto& p : layer->parameters()) p.set_requires_grad(false);
}

torch::Tensor LanguageEncoderImpl::forward(torch::Tensor txt_embeds, const torch::Tensor& txt_masks) {
  const auto mask = extend_neg_masks(txt_masks);
  for (const auto& m : *layer) txt_embeds = m->as<BertLayer>()->forward(txt_embeds, mask);
  return update_lang_bert ? txt_embeds : txt_embeds.detach();
}

GraphLXRTXLayerImpl::GraphLXRTXLayerImpl(const DuetConfig& c) {
  if (c.use_lang2visn_attn) {
    lang_self_att = register_module("lang_self_att", BertAttention(c, "self"));
    lang_inter = register_module("lang_inter", BertIntermediate(c));
    lang_output = register_module("lang_output", BertResidualOutput(c, c.intermediate_size));
  }
  visn_self_att = register_module("visn_self_att", BertAttention(c, "self"));
  visn_inter = register_module("visn_inter", BertIntermediate(c));
  visn_output = register_module("visn_output", BertResidualOutput(c, c.intermediate_size));
  visual_attention = register_module("visual_attention", BertAttention(c, "att"));
}

torch::Tensor GraphLXRTXLayerImpl::forward(const torch::Tensor& lang, const torch::Tensor& lang_mask,
                                           const torch::Tensor& visn, const torch::Tensor& visn_mask,
                                           const std::pair<torch::Tensor, torch::Tensor>* lang_kv) {
  auto x = lang_kv ? visual_attention->forward_cached(visn, *lang_kv, lang_mask) : visual_attention(visn, lang, lang_mask);
  x = visn_self_att(x, x, visn_mask);
  return visn_output(visn_inter(x), x);
}

CrossmodalEncoderImpl::CrossmodalEncoderImpl(const DuetConfig& c) {
  x_layers = register_module("x_layers", nn::ModuleList());
  for (int i = 0; i < c.num_x_layers; ++i) x_layers->push_back(GraphLXRTXLayer(c));
}

torch::Tensor CrossmodalEncoderImpl::forward(const torch::Tensor& txt_embeds, const torch::Tensor& txt_masks,
                                             torch::Tensor img_embeds, const torch::Tensor& img_masks,
                                             const torch::Tensor& graph_sprels, const TextKeyValues* text_kv) {
  const auto txt_mask = extend_neg_masks(txt_masks);
  auto img_mask = extend_neg_masks(img_masks);
  if (graph_sprels.defined()) img_mask = img_mask + graph_sprels;  // the same sum in every layer
  if (text_kv && text_kv->layers.size() != x_layers->size())
    throw std::invalid_argument("duet: text keys / values of " + std::to_string(text_kv->layers.size()) +
                                " layers for " + std::to_string(x_layers->size()) + " cross-modal layers");
  for (size_t i = 0; i < x_layers->size(); ++i)
    img_embeds = x_layers[i]->as<GraphLXRTXLayer>()->forward(txt_embeds, txt_mask, img_embeds, img_mask,
                                                             text_kv ? &text_kv->layers[i] : nullptr);
  return img_embeds;
}

TextKeyValues CrossmodalEncoderImpl::text_key_values(const torch::Tensor& txt_embeds) {
  TextKeyValues kv;
  for (const auto& m : *x_layers) {
    auto [k, v] = m->as<GraphLXRTXLayer>()->visual_attention->heads->key_values(txt_embeds);
    kv.layers.emplace_back(k.contiguous(), v.contiguous());  // copied once, not by every step's matmul
  }
  return kv;
}

MultiheadSelfAttentionImpl::MultiheadSelfAttentionImpl(int64_t embed_dim, int64_t heads_, double dropout_)
    : heads(heads_), dropout(dropout_) {
  in_proj_weight = register_parameter("in_proj_weight", torch::empty({3 * embed_dim, embed_dim}));
  in_proj_bias = register_parameter("in_proj_bias", torch::zeros({3 * embed_dim}));
  out_proj = register_module("out_proj", nn::Linear(embed_dim, embed_dim));
  nn::init::xavier_uniform_(in_proj_weight);
}

torch::Tensor MultiheadSelfAttentionImpl::forward(const torch::Tensor& x, const torch::Tensor& key_padding_mask) {
  const auto qkv = F::linear(x, in_proj_weight, in_proj_bias).chunk(3, -1);
  const auto q = split_heads(qkv[0], heads), k = split_heads(qkv[1], heads), v = split_heads(qkv[2], heads);
  // torch's multi_head_attention_forward: q scaled first, -inf on padded keys.
  auto scores = torch::matmul(q / std::sqrt(static_cast<double>(q.size(-1))), k.transpose(-1, -2));
  scores = scores.masked_fill(key_padding_mask.unsqueeze(1).unsqueeze(2), -std::numeric_limits<float>::infinity());
  auto probs = torch::softmax(scores, -1);
  if (is_training() && dropout > 0) probs = F::dropout(probs, F::DropoutFuncOptions().p(dropout).training(true));
  return out_proj(merge_heads(torch::matmul(probs, v)));
}

TransformerEncoderLayerImpl::TransformerEncoderLayerImpl(const DuetConfig& c) : gelu(is_gelu(c)) {
  self_attn = register_module("self_attn",
                              MultiheadSelfAttention(c.hidden_size, c.num_attention_heads, c.hidden_dropout_prob));
  linear1 = register_module("linear1", nn::Linear(c.hidden_size, c.intermediate_size));
  dropout = register_module("dropout", nn::Dropout(c.hidden_dropout_prob));
  linear2 = register_module("linear2", nn::Linear(c.intermediate_size, c.hidden_size));
  norm1 = register_module("norm1", bert_layer_norm(c.hidden_size, 1e-5));
  norm2 = register_module("norm2", bert_layer_norm(c.hidden_size, 1e-5));
  dropout1 = register_module("dropout1", nn::Dropout(c.hidden_dropout_prob));
  dropout2 = register_module("dropout2", nn::Dropout(c.hidden_dropout_prob));
}

torch::Tensor TransformerEncoderLayerImpl::forward(const torch::Tensor& src, const torch::Tensor& key_padding_mask) {
  auto x = src + dropout1(self_attn(norm1(src), key_padding_mask));
  return x + dropout2(linear2(dropout(activation(linear1(norm2(x)), gelu))));
}

TransformerEncoderImpl::TransformerEncoderImpl(const DuetConfig& c, int num_layers) {
  layers = register_module("layers", nn::ModuleList());
  for (int i = 0; i < num_layers; ++i) layers->push_back(TransformerEncoderLayer(c));
  norm = register_module("norm", bert_layer_norm(c.hidden_size));
}

torch::Tensor TransformerEncoderImpl::forward(torch::Tensor src, const torch::Tensor& key_padding_mask) {
  for (const auto& m : *layers) src = m->as<TransformerEncoderLayer>()->forward(src, key_padding_mask);
  return norm(src);
}

ClsPredictionImpl::ClsPredictionImpl(int64_t hidden_size, int64_t input_size) {
  net = register_module("net", nn::Sequential(nn::Linear(input_size, hidden_size), nn::ReLU(),
                                              bert_layer_norm(hidden_size), nn::Linear(hidden_size, 1)));
}

}  // namespace mic_duet
