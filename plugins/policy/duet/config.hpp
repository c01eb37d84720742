// DUET's model configuration (the sizes and switches GlocalTextPathNavCMT reads).
#pragma once

#include <string>

namespace mic_duet {

// DUET's model config JSON (pretrain_src/config/reverie_obj_model_config.json
// layout), read the way get_vlnbert_models() builds the fine-tuning config:
// use_lang2visn_attn is forced off and max_action_steps to 100 there.
struct DuetConfig {
  int hidden_size = 768, num_attention_heads = 12, intermediate_size = 3072;
  int num_l_layers = 9, num_pano_layers = 2, num_x_layers = 4;
  int vocab_size = 30522, type_vocab_size = 2, max_position_embeddings = 512, max_action_steps = 100;
  int image_feat_size = 768, angle_feat_size = 4, obj_feat_size = 768;
  double layer_norm_eps = 1e-12, hidden_dropout_prob = 0.1, attention_probs_dropout_prob = 0.1;
  std::string hidden_act = "gelu";  // "gelu" (erf) or "relu"
  bool graph_sprels = true, glocal_fuse = true, use_lang2visn_attn = false;
  // DUET's fine-tuning switches (parser.py): frozen parts get requires_grad false.
  bool fix_lang_embedding = false, fix_pano_embedding = false, fix_local_branch = false;

  static DuetConfig from_json_file(const std::string& path);  // errors name file and field
};

}  // namespace mic_duet
