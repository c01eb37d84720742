// DUET's navigation model, GlocalTextPathNavCMT (Chen et al., CVPR 2022;
// cshizhe/VLN-DUET map_nav_src/models/vilmodel.py), ported to libtorch so
// that its eval outputs equal DUET's (scripts/duet_parity.py checks it) and
// its parameter names equal DUET's state_dict keys (checkpoint.hpp loads
// DUET's weights by name).
//
// Three forward modes, as DUET's agent calls them: the text once per
// instruction, the panorama once per step, the navigation (global map +
// local viewpoint branches, their fusion and object grounding) once per step.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "config.hpp"
#include "model_layers.hpp"

namespace mic_duet {

struct PanoramaInput {            // DUET's _panorama_feature_variable, batch-first, padded
  torch::Tensor view_img_fts;     // B x V x image_feat_size (float)
  torch::Tensor obj_img_fts;      // B x O x obj_feat_size, or undefined (no objects)
  torch::Tensor loc_fts;          // B x (V+O) x (angle_feat_size + 3)
  torch::Tensor nav_types;        // B x (V+O) long: 1 candidate view, 0 other view, 2 object
  torch::Tensor view_lens, obj_lens;  // B long
};
struct PanoramaOutput { torch::Tensor embeds, masks; };  // B x L x H, B x L bool

// The text's keys and values in every cross-modal layer of both branches.
// They depend on the text alone, so an agent computes them once per
// instruction (GlocalTextPathNavCMTImpl::text_memory) and passes them with
// each navigation step instead of projecting the text again at every step;
// the outputs are the same.
struct TextMemory {
  TextKeyValues global, local;
};

struct NavigationInput {          // DUET's _nav_gmap_variable + _nav_vp_variable
  torch::Tensor txt_embeds, txt_masks;
  torch::Tensor gmap_img_embeds, gmap_step_ids, gmap_pos_fts, gmap_masks, gmap_pair_dists, gmap_visited_masks;
  std::vector<std::vector<std::string>> gmap_vpids;     // "" stands for DUET's None (the stop token)
  torch::Tensor vp_img_embeds, vp_pos_fts, vp_masks, vp_nav_masks, vp_obj_masks;  // vp_obj_masks may be undefined
  std::vector<std::vector<std::string>> vp_cand_vpids;  // "" for None
  std::shared_ptr<const TextMemory> txt_memory;         // optional: text_memory(txt_embeds) of this text
};
struct NavigationOutput { torch::Tensor gmap_embeds, vp_embeds, global_logits, local_logits, fused_logits, obj_logits; };

// The modules DUET's ImageEmbeddings holds (the panorama's token embeddings and encoder).
class ImageEmbeddingsImpl : public torch::nn::Module {
 public:
  explicit ImageEmbeddingsImpl(const DuetConfig& c);
  torch::nn::Linear img_linear{nullptr}, loc_linear{nullptr}, obj_linear{nullptr};
  torch::nn::LayerNorm img_layer_norm{nullptr}, loc_layer_norm{nullptr}, obj_layer_norm{nullptr}, layer_norm{nullptr};
  torch::nn::Embedding nav_type_embedding{nullptr};
  torch::nn::Dropout dropout{nullptr};
  TransformerEncoder pano_encoder{nullptr};  // null when num_pano_layers is 0
};
TORCH_MODULE(ImageEmbeddings);

// DUET's LocalVPEncoder: the current viewpoint's tokens (stop + panorama) against the text.
class LocalVPEncoderImpl : public torch::nn::Module {
 public:
  explicit LocalVPEncoderImpl(const DuetConfig& c);
  torch::nn::Sequential vp_pos_embeddings{nullptr};
  CrossmodalEncoder encoder{nullptr};
};
TORCH_MODULE(LocalVPEncoder);

// DUET's GlobalMapEncoder: the graph's nodes (stop + every node seen) against the text.
class GlobalMapEncoderImpl : public torch::nn::Module {
 public:
  explicit GlobalMapEncoderImpl(const DuetConfig& c);
  torch::nn::Sequential gmap_pos_embeddings{nullptr};
  torch::nn::Embedding gmap_step_embeddings{nullptr};
  CrossmodalEncoder encoder{nullptr};
  torch::nn::Linear sprel_linear{nullptr};  // null without graph_sprels
};
TORCH_MODULE(GlobalMapEncoder);

class GlocalTextPathNavCMTImpl : public torch::nn::Module {
 public:
  explicit GlocalTextPathNavCMTImpl(const DuetConfig& config);
  torch::Tensor forward_text(const torch::Tensor& txt_ids, const torch::Tensor& txt_masks);
  PanoramaOutput forward_panorama(const PanoramaInput& in);
  NavigationOutput forward_navigation(const NavigationInput& in);
  std::shared_ptr<const TextMemory> text_memory(const torch::Tensor& txt_embeds);
  const DuetConfig& config() const { return config_; }

  BertEmbeddings embeddings{nullptr};
  LanguageEncoder lang_encoder{nullptr};
  ImageEmbeddings img_embeddings{nullptr};
  LocalVPEncoder local_encoder{nullptr};
  GlobalMapEncoder global_encoder{nullptr};
  ClsPrediction global_sap_head{nullptr}, local_sap_head{nullptr};
  ClsPrediction sap_fuse_linear{nullptr};  // null without glocal_fuse (fixed weights 0.5)
  ClsPrediction og_head{nullptr};          // null when obj_feat_size is 0

 private:
  torch::Tensor fuse_logits(const torch::Tensor& global_logits, const torch::Tensor& local_logits,
                            const NavigationInput& in) const;
  DuetConfig config_;
};
TORCH_MODULE(GlocalTextPathNavCMT);

}  // namespace mic_duet
