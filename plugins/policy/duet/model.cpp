#include "model.hpp"

#include <limits>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

namespace mic_duet {

namespace nn = torch::nn;

namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("duet model: " + what);
}
}  // namespace

ImageEmbeddingsImpl::ImageEmbeddingsImpl(const DuetConfig& c) {
  img_linear = register_module("img_linear", nn::Linear(c.image_feat_size, c.hidden_size));
  img_layer_norm = register_module("img_layer_norm", bert_layer_norm(c.hidden_size));
  loc_linear = register_module("loc_linear", nn::Linear(c.angle_feat_size + 3, c.hidden_size));
  loc_layer_norm = register_module("loc_layer_norm", bert_layer_norm(c.hidden_size));
  // Objects share the view projection when their features have the views' width.
  if (c.obj_feat_size > 0 && c.obj_feat_size != c.image_feat_size) {
    obj_linear = register_module("obj_linear", nn::Linear(c.obj_feat_size, c.hidden_size));
    obj_layer_norm = register_module("obj_layer_norm", bert_layer_norm(c.hidden_size));
  }
  nav_type_embedding = register_module("nav_type_embedding", nn::Embedding(3, c.hidden_size));
  layer_norm = register_module("layer_norm", bert_layer_norm(c.hidden_size));
  dropout = register_module("dropout", nn::Dropout(c.hidden_dropout_prob));
  if (c.num_pano_layers > 0) pano_encoder = register_module("pano_encoder", TransformerEncoder(c, c.num_pano_layers));
}

LocalVPEncoderImpl::LocalVPEncoderImpl(const DuetConfig& c) {
  vp_pos_embeddings = register_module(
      "vp_pos_embeddings", nn::Sequential(nn::Linear(c.angle_feat_size * 2 + 6, c.hidden_size), bert_layer_norm(c.hidden_size)));
  encoder = register_module("encoder", CrossmodalEncoder(c));
}

GlobalMapEncoderImpl::GlobalMapEncoderImpl(const DuetConfig& c) {
  gmap_pos_embeddings = register_module(
      "gmap_pos_embeddings", nn::Sequential(nn::Linear(c.angle_feat_size + 3, c.hidden_size), bert_layer_norm(c.hidden_size)));
  gmap_step_embeddings = register_module("gmap_step_embeddings", nn::Embedding(c.max_action_steps, c.hidden_size));
  encoder = register_module("encoder", CrossmodalEncoder(c));
  if (c.graph_sprels) sprel_linear = register_module("sprel_linear", nn::Linear(1, 1));
}

GlocalTextPathNavCMTImpl::GlocalTextPathNavCMTImpl(const DuetConfig& c) : config_(c) {
  embeddings = register_module("embeddings", BertEmbeddings(c));
  lang_encoder = register_module("lang_encoder", LanguageEncoder(c));
  img_embeddings = register_module("img_embeddings", ImageEmbeddings(c));
  local_encoder = register_module("local_encoder", LocalVPEncoder(c));
  global_encoder = register_module("global_encoder", GlobalMapEncoder(c));
  global_sap_head = register_module("global_sap_head", ClsPrediction(c.hidden_size, c.hidden_size));
  local_sap_head = register_module("local_sap_head", ClsPrediction(c.hidden_size, c.hidden_size));
  if (c.glocal_fuse) sap_fuse_linear = register_module("sap_fuse_linear", ClsPrediction(c.hidden_size, 2 * c.hidden_size));
  if (c.obj_feat_size > 0) og_head = register_module("og_head", ClsPrediction(c.hidden_size, c.hidden_size));

  auto freeze = [](const nn::Module& m) {
    for (auto p : m.parameters()) p.set_requires_grad(false);
  };
  if (c.fix_lang_embedding || c.fix_local_branch) {
    freeze(*embeddings);
    freeze(*lang_encoder);
  }
  if (c.fix_pano_embedding || c.fix_local_branch) freeze(*img_embeddings);
  if (c.fix_local_branch) {
    freeze(*local_encoder);
    freeze(*local_sap_head);
    if (og_head) freeze(*og_head);
  }
}

torch::Tensor GlocalTextPathNavCMTImpl::forward_text(const torch::Tensor& txt_ids, const torch::Tensor& txt_masks) {
  const auto txt_embeds = embeddings(txt_ids, torch::zeros_like(txt_ids));
  return lang_encoder(txt_embeds, txt_masks);
}

PanoramaOutput GlocalTextPathNavCMTImpl::forward_panorama(const PanoramaInput& in) {
  auto& e = *img_embeddings;
  const auto view_embeds = e.img_layer_norm(e.img_linear(in.view_img_fts));
  torch::Tensor img_embeds, pano_lens;
  if (in.obj_img_fts.defined()) {
    const auto obj_embeds = e.obj_linear ? e.obj_layer_norm(e.obj_linear(in.obj_img_fts))
                                         : e.img_layer_norm(e.img_linear(in.obj_img_fts));
    pano_lens = in.view_lens + in.obj_lens;
    // Each example's views [:view_len] then its objects [:obj_len], zero-padded
    // to the longest (DUET's per-example cat + pad_tensors_wgrad), as one gather.
    const int64_t V = view_embeds.size(1), L = pano_lens.max().item<int64_t>();
    const auto pos = torch::arange(L, in.view_lens.options()).unsqueeze(0);
    const auto view_lens = in.view_lens.unsqueeze(1);
    auto index = torch::where(pos < view_lens, pos, pos - view_lens + V);
    index = index.clamp_max(V + obj_embeds.size(1) - 1);
    const auto both = torch::cat({view_embeds, obj_embeds}, 1);
    img_embeds = both.gather(1, index.unsqueeze(2).expand({-1, -1, both.size(2)}));
    img_embeds = img_embeds.masked_fill((pos >= pano_lens.unsqueeze(1)).unsqueeze(2), 0.0);
  } else {
    img_embeds = view_embeds;
    pano_lens = in.view_lens;
  }
  require(in.loc_fts.size(1) == img_embeds.size(1) && in.nav_types.size(1) == img_embeds.size(1),
          "panorama: loc_fts / nav_types have " + std::to_string(in.loc_fts.size(1)) + " / " +
              std::to_string(in.nav_types.size(1)) + " tokens, the views and objects " +
              std::to_string(img_embeds.size(1)));
  const auto type_one = torch::ones({1, 1}, in.nav_types.options());
  auto pano_embeds = img_embeds + e.loc_layer_norm(e.loc_linear(in.loc_fts)) + e.nav_type_embedding(in.nav_types) +
                     embeddings->token_type_embeddings(type_one);
  pano_embeds = e.dropout(e.layer_norm(pano_embeds));
  const auto pano_masks = gen_seq_masks(pano_lens);
  require(pano_masks.size(1) == pano_embeds.size(1), "panorama: the longest example has " +
                                                         std::to_string(pano_masks.size(1)) + " tokens, the inputs " +
                                                         std::to_string(pano_embeds.size(1)));
  if (e.pano_encoder) pano_embeds = e.pano_encoder(pano_embeds, pano_masks.logical_not());
  return {pano_embeds, pano_masks};
}

NavigationOutput GlocalTextPathNavCMTImpl::forward_navigation(const NavigationInput& in) {
  auto& g = *global_encoder;
  auto gmap_embeds = in.gmap_img_embeds + g.gmap_step_embeddings(in.gmap_step_ids) +
                     g.gmap_pos_embeddings->forward(in.gmap_pos_fts);
  torch::Tensor graph_sprels;
  if (g.sprel_linear) graph_sprels = g.sprel_linear(in.gmap_pair_dists.unsqueeze(3)).squeeze(3).unsqueeze(1);
  const TextMemory* memory = in.txt_memory.get();
  gmap_embeds = g.encoder(in.txt_embeds, in.txt_masks, gmap_embeds, in.gmap_masks, graph_sprels,
                          memory ? &memory->global : nullptr);

  auto vp_embeds = in.vp_img_embeds + local_encoder->vp_pos_embeddings->forward(in.vp_pos_fts);
  vp_embeds = local_encoder->encoder(in.txt_embeds, in.txt_masks, vp_embeds, in.vp_masks, torch::Tensor(),
                                     memory ? &memory->local : nullptr);

  torch::Tensor fuse_weights;
  if (sap_fuse_linear) {
    fuse_weights = torch::sigmoid(sap_fuse_linear(torch::cat({gmap_embeds.select(1, 0), vp_embeds.select(1, 0)}, 1)));
  } else {
    fuse_weights = torch::full({gmap_embeds.size(0), 1}, 0.5, gmap_embeds.options());
  }
  auto global_logits = global_sap_head(gmap_embeds).squeeze(2) * fuse_weights;
  global_logits = global_logits.masked_fill(in.gmap_visited_masks.to(torch::kBool), -kInf)
                      .masked_fill(in.gmap_masks.logical_not(), -kInf);
  auto local_logits = local_sap_head(vp_embeds).squeeze(2) * (1 - fuse_weights);
  local_logits = local_logits.masked_fill(in.vp_nav_masks.logical_not(), -kInf);

  NavigationOutput out;
  out.gmap_embeds = gmap_embeds;
  out.vp_embeds = vp_embeds;
  out.fused_logits = fuse_logits(global_logits, local_logits, in);
  out.global_logits = global_logits;
  out.local_logits = local_logits;
  if (in.vp_obj_masks.defined()) {
    require(static_cast<bool>(og_head), "vp_obj_masks given but the config has no objects (obj_feat_size 0)");
    out.obj_logits = og_head(vp_embeds).squeeze(2).masked_fill(in.vp_obj_masks.logical_not(), -kInf);
  }
  return out;
}

std::shared_ptr<const TextMemory> GlocalTextPathNavCMTImpl::text_memory(const torch::Tensor& txt_embeds) {
  return std::make_shared<const TextMemory>(TextMemory{global_encoder->encoder->text_key_values(txt_embeds),
                                                       local_encoder->encoder->text_key_values(txt_embeds)});
}

// DUET's dynamic fusion: a node gets its global score plus the local score
// of the candidate view that leads to it; an unvisited node that is not a
// candidate here (reached by going back) gets the summed local scores of the
// candidates that lead to visited nodes; stop adds the local stop score.
// The per-example rule is resolved on the host from the viewpoint ids into
// a source index per node, then applied to the whole batch at once.
torch::Tensor GlocalTextPathNavCMTImpl::fuse_logits(const torch::Tensor& global_logits,
                                                    const torch::Tensor& local_logits,
                                                    const NavigationInput& in) const {
  const int64_t B = global_logits.size(0), G = global_logits.size(1), V = local_logits.size(1);
  require(static_cast<int64_t>(in.gmap_vpids.size()) == B && static_cast<int64_t>(in.vp_cand_vpids.size()) == B,
          "gmap_vpids / vp_cand_vpids must have one list per example (" + std::to_string(B) + ")");
  enum : int64_t { kNone = 0, kCandidate = 1, kBacktrack = 2 };
  auto kind = torch::zeros({B, G}, torch::kLong), source = torch::zeros({B, G}, torch::kLong);
  auto backtrack = torch::zeros({B, V}, torch::kBool);
  auto kind_a = kind.accessor<int64_t, 2>(), source_a = source.accessor<int64_t, 2>();
  auto backtrack_a = backtrack.accessor<bool, 2>();
  const auto visited_mask = in.gmap_visited_masks.to(torch::kCPU, torch::kBool);
  const auto visited_a = visited_mask.accessor<bool, 2>();
  for (int64_t i = 0; i < B; ++i) {
    const auto& nodes = in.gmap_vpids[i];
    const auto& cands = in.vp_cand_vpids[i];
    require(static_cast<int64_t>(nodes.size()) <= G && static_cast<int64_t>(cands.size()) <= V,
            "example " + std::to_string(i) + ": more viewpoint ids than graph nodes or viewpoint tokens");
    std::unordered_set<std::string> visited;
    for (size_t j = 0; j < nodes.size(); ++j)
      if (visited_a[i][j]) visited.insert(nodes[j]);
    std::unordered_map<std::string, int64_t> cand_index;  // later duplicates win, as in DUET's dict
    for (size_t j = 1; j < cands.size(); ++j) {
      if (visited.count(cands[j])) backtrack_a[i][j] = true;
      else cand_index[cands[j]] = static_cast<int64_t>(j);
    }
    kind_a[i][0] = kCandidate;  // stop: + local stop score (source 0)
    for (size_t j = 1; j < nodes.size(); ++j) {
      if (visited.count(nodes[j])) continue;
      const auto found = cand_index.find(nodes[j]);
      kind_a[i][j] = found != cand_index.end() ? kCandidate : kBacktrack;
      if (found != cand_index.end()) source_a[i][j] = found->second;
    }
  }
  const auto device = global_logits.device();
  kind = kind.to(device);
  const auto backtrack_logits = torch::where(backtrack.to(device), local_logits, torch::zeros_like(local_logits)).sum(1);
  const auto from_candidate = local_logits.gather(1, source.to(device));
  const auto zero = torch::zeros_like(global_logits);
  const auto added = torch::where(kind == kCandidate, from_candidate,
                                  torch::where(kind == kBacktrack, backtrack_logits.unsqueeze(1).expand({B, G}), zero));
  return global_logits + added;
}

}  // namespace mic_duet
