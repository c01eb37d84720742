// The building blocks of DUET's model (vilmodel.py's BERT / LXMERT layers and
// transformer.py's pre-norm encoder), each registering its submodules under
// DUET's attribute names so that parameter names equal DUET's state_dict keys.
#pragma once

#include <utility>
#include <vector>

#include <torch/torch.h>

#include "config.hpp"

namespace mic_duet {

// (1 - mask) * -10000 as N x 1 x 1 x L (ops.extend_neg_masks).
torch::Tensor extend_neg_masks(const torch::Tensor& masks);
// B x max_len bool, true below each length (ops.gen_seq_masks with max_len = max(lens)).
torch::Tensor gen_seq_masks(const torch::Tensor& lens);

class BertEmbeddingsImpl : public torch::nn::Module {
 public:
  explicit BertEmbeddingsImpl(const DuetConfig& c);
  torch::Tensor forward(const torch::Tensor& input_ids, const torch::Tensor& token_type_ids);
  torch::nn::Embedding word_embeddings{nullptr}, position_embeddings{nullptr}, token_type_embeddings{nullptr};
  torch::nn::LayerNorm LayerNorm{nullptr};
  torch::nn::Dropout dropout{nullptr};
};
TORCH_MODULE(BertEmbeddings);

// Query / key / value projections and scaled dot-product attention with an
// additive mask (BertSelfAttention, and BertOutAttention when the context differs).
class BertAttentionHeadsImpl : public torch::nn::Module {
 public:
  BertAttentionHeadsImpl(const DuetConfig& c);
  torch::Tensor forward(const torch::Tensor& hidden, const torch::Tensor& context, const torch::Tensor& mask);
  // The context's keys and values split into heads, and attention over them.
  std::pair<torch::Tensor, torch::Tensor> key_values(const torch::Tensor& context);
  torch::Tensor attend(const torch::Tensor& hidden, const torch::Tensor& keys, const torch::Tensor& values,
                       const torch::Tensor& mask);
  torch::nn::Linear query{nullptr}, key{nullptr}, value{nullptr};
  torch::nn::Dropout dropout{nullptr};
  int64_t heads;
};
TORCH_MODULE(BertAttentionHeads);

// dense -> dropout -> LayerNorm(x + residual) (BertSelfOutput and BertOutput).
class BertResidualOutputImpl : public torch::nn::Module {
 public:
  BertResidualOutputImpl(const DuetConfig& c, int64_t in_size);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& residual);
  torch::nn::Linear dense{nullptr};
  torch::nn::LayerNorm LayerNorm{nullptr};
  torch::nn::Dropout dropout{nullptr};
};
TORCH_MODULE(BertResidualOutput);

// BertAttention (`self` + `output`) and BertXAttention (`att` + `output`).
class BertAttentionImpl : public torch::nn::Module {
 public:
  BertAttentionImpl(const DuetConfig& c, const char* heads_name);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& context, const torch::Tensor& mask);
  // With the context's keys / values already computed (BertAttentionHeads::key_values).
  torch::Tensor forward_cached(const torch::Tensor& x, const std::pair<torch::Tensor, torch::Tensor>& context_kv,
                               const torch::Tensor& mask);
  BertAttentionHeads heads{nullptr};
  BertResidualOutput output{nullptr};
};
TORCH_MODULE(BertAttention);

class BertIntermediateImpl : public torch::nn::Module {
 public:
  explicit BertIntermediateImpl(const DuetConfig& c);
  torch::Tensor forward(const torch::Tensor& x);
  torch::nn::Linear dense{nullptr};
  bool gelu;  // else relu
};
TORCH_MODULE(BertIntermediate);

class BertLayerImpl : public torch::nn::Module {
 public:
  explicit BertLayerImpl(const DuetConfig& c);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& mask);
  BertAttention attention{nullptr};
  BertIntermediate intermediate{nullptr};
  BertResidualOutput output{nullptr};
};
TORCH_MODULE(BertLayer);

// The language encoder: num_l_layers BERT layers over the embedded words.
class LanguageEncoderImpl : public torch::nn::Module {
 public:
  explicit LanguageEncoderImpl(const DuetConfig& c);
  torch::Tensor forward(torch::Tensor txt_embeds, const torch::Tensor& txt_masks);
  torch::nn::ModuleList layer{nullptr};
  bool update_lang_bert;
};
TORCH_MODULE(LanguageEncoder);

// GraphLXRTXLayer: visual tokens attend to the text, then to each other (plus
// the graph's spatial relations), then a feed-forward block.
class GraphLXRTXLayerImpl : public torch::nn::Module {
 public:
  explicit GraphLXRTXLayerImpl(const DuetConfig& c);
  // lang_kv: the text's keys / values of visual_attention, or null to compute them from lang.
  torch::Tensor forward(const torch::Tensor& lang, const torch::Tensor& lang_mask, const torch::Tensor& visn,
                        const torch::Tensor& visn_mask, const std::pair<torch::Tensor, torch::Tensor>* lang_kv);
  BertAttention visual_attention{nullptr}, visn_self_att{nullptr};
  BertIntermediate visn_inter{nullptr};
  BertResidualOutput visn_output{nullptr};
  // Only with use_lang2visn_attn (pretraining); the navigation forward never runs them.
  BertAttention lang_self_att{nullptr};
  BertIntermediate lang_inter{nullptr};
  BertResidualOutput lang_output{nullptr};
};
TORCH_MODULE(GraphLXRTXLayer);

// The text's keys and values in each cross-modal layer (they depend on the text only).
struct TextKeyValues {
  std::vector<std::pair<torch::Tensor, torch::Tensor>> layers;
};

class CrossmodalEncoderImpl : public torch::nn::Module {
 public:
  explicit CrossmodalEncoderImpl(const DuetConfig& c);
  // graph_sprels: B x 1 x L x L added to the visual self-attention mask, or
  // undefined; text_kv: text_key_values(txt_embeds), or null to compute them.
  torch::Tensor forward(const torch::Tensor& txt_embeds, const torch::Tensor& txt_masks, torch::Tensor img_embeds,
                        const torch::Tensor& img_masks, const torch::Tensor& graph_sprels,
                        const TextKeyValues* text_kv = nullptr);
  TextKeyValues text_key_values(const torch::Tensor& txt_embeds);
  torch::nn::ModuleList x_layers{nullptr};
};
TORCH_MODULE(CrossmodalEncoder);

// torch.nn.MultiheadAttention's parameters (in_proj_weight, in_proj_bias,
// out_proj) and its self-attention with a key padding mask, batch-first.
class MultiheadSelfAttentionImpl : public torch::nn::Module {
 public:
  MultiheadSelfAttentionImpl(int64_t embed_dim, int64_t heads, double dropout);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& key_padding_mask);
  torch::Tensor in_proj_weight, in_proj_bias;
  torch::nn::Linear out_proj{nullptr};
  int64_t heads;
  double dropout;
};
TORCH_MODULE(MultiheadSelfAttention);

// transformer.py's TransformerEncoderLayer with normalize_before=True (as
// ops.create_transformer_encoder makes it): norm1/norm2 keep LayerNorm's
// default eps 1e-5, the activation is F.gelu / F.relu.
class TransformerEncoderLayerImpl : public torch::nn::Module {
 public:
  explicit TransformerEncoderLayerImpl(const DuetConfig& c);
  torch::Tensor forward(const torch::Tensor& src, const torch::Tensor& key_padding_mask);
  MultiheadSelfAttention self_attn{nullptr};
  torch::nn::Linear linear1{nullptr}, linear2{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
  torch::nn::Dropout dropout{nullptr}, dropout1{nullptr}, dropout2{nullptr};
  bool gelu;
};
TORCH_MODULE(TransformerEncoderLayer);

// The panorama encoder: pre-norm layers, then a final LayerNorm (eps 1e-12).
class TransformerEncoderImpl : public torch::nn::Module {
 public:
  TransformerEncoderImpl(const DuetConfig& c, int num_layers);
  torch::Tensor forward(torch::Tensor src, const torch::Tensor& key_padding_mask);
  torch::nn::ModuleList layers{nullptr};
  torch::nn::LayerNorm norm{nullptr};
};
TORCH_MODULE(TransformerEncoder);

// ClsPrediction: Linear -> ReLU -> LayerNorm(eps 1e-12) -> Linear(1), as `net`.
class ClsPredictionImpl : public torch::nn::Module {
 public:
  ClsPredictionImpl(int64_t hidden_size, int64_t input_size);
  torch::Tensor forward(const torch::Tensor& x) { return net->forward(x); }
  torch::nn::Sequential net{nullptr};
};
TORCH_MODULE(ClsPrediction);

// A LayerNorm of DUET's eps 1e-12 (BertLayerNorm(hidden, eps=1e-12) where vilmodel.py hard-codes it).
torch::nn::LayerNorm bert_layer_norm(int64_t size, double eps = 1e-12);

}  // namespace mic_duet
