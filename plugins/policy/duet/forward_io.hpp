// The model's three forward modes on named tensors, as mic-duet-forward runs
// them and the parity fixture test checks them.
//
// Input names are DUET's batch keys: txt_ids, txt_masks (language);
// view_img_fts, obj_img_fts (optional), loc_fts, nav_types, view_lens,
// obj_lens (panorama); txt_embeds, txt_masks, gmap_img_embeds, gmap_step_ids,
// gmap_pos_fts, gmap_masks, gmap_pair_dists, gmap_visited_masks, gmap_vpids,
// vp_img_embeds, vp_pos_fts, vp_masks, vp_nav_masks, vp_obj_masks (optional),
// vp_cand_vpids (navigation). A mode runs when its first input is present.
// Viewpoint id lists are int64 B x N: an id >= 0 per viewpoint, -1 for
// DUET's None (the stop token), -2 after the end of the example's list.
// Outputs: txt_embeds, pano_embeds, pano_masks, gmap_embeds, vp_embeds,
// global_logits, local_logits, fused_logits, obj_logits.
#pragma once

#include <map>
#include <string>

#include <torch/torch.h>

#include "model.hpp"

namespace mic_duet {

// Every tensor of the file, copied out (F32, I64, I32, BOOL; others are an error naming the tensor).
std::map<std::string, torch::Tensor> read_tensors(const std::string& path);
// Writes the tensors (float as F32, long as I64, bool as BOOL).
void write_tensors(const std::string& path, const std::map<std::string, torch::Tensor>& tensors);

// The lists of a viewpoint id tensor (see above); `name` is for errors.
std::vector<std::vector<std::string>> vpid_lists(const torch::Tensor& ids, const std::string& name);

// Runs the modes whose inputs are present (eval or train as the model is set);
// an input name no mode reads, or a mode missing an input, is an error.
std::map<std::string, torch::Tensor> run_modes(GlocalTextPathNavCMT& model,
                                               const std::map<std::string, torch::Tensor>& inputs);

// The navigation mode's inputs of `named` (the names above).
NavigationInput navigation_input(const std::map<std::string, torch::Tensor>& named);

// One episode as DUET's agent runs the model: forward_text on txt_ids /
// txt_masks, then `steps` times forward_panorama and forward_navigation on
// the inputs' step (navigation reads this episode's text embeddings).
void run_episode(GlocalTextPathNavCMT& model, const std::map<std::string, torch::Tensor>& inputs, int steps);

}  // namespace mic_duet
