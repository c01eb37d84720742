#include "rollout.hpp"

#include <algorithm>
#include <stdexcept>

namespace mic_duet {

namespace {

// Zero-padded B x max_len x ... from per-row tensors (DUET's pad_tensors).
torch::Tensor pad_rows(const std::vector<torch::Tensor>& rows) {
  int64_t max_len = 0;
  for (const auto& r : rows) max_len = std::max(max_len, r.size(0));
  auto sizes = rows.front().sizes().vec();
  sizes.insert(sizes.begin(), static_cast<int64_t>(rows.size()));
  sizes[1] = max_len;
  auto out = torch::zeros(sizes, rows.front().options());
  for (std::size_t b = 0; b < rows.size(); ++b)
    if (rows[b].size(0) > 0) out[static_cast<int64_t>(b)].narrow(0, 0, rows[b].size(0)).copy_(rows[b]);
  return out;
}

torch::Tensor seq_masks(const std::vector<int64_t>& lens, torch::Device device) {
  const int64_t max_len = *std::max_element(lens.begin(), lens.end());
  auto l = torch::tensor(lens, torch::kLong).unsqueeze(1);
  return (torch::arange(max_len, torch::kLong).unsqueeze(0) < l).to(device);
}

torch::Tensor floats(std::vector<float> v, std::vector<int64_t> shape) {
  return torch::from_blob(v.data(), shape, torch::kFloat).clone();
}

}  // namespace

Fusion parse_fusion(const std::string& name) {
  if (name == "global") return Fusion::Global;
  if (name == "local") return Fusion::Local;
  if (name == "avg") return Fusion::Avg;
  if (name == "dynamic") return Fusion::Dynamic;
  throw std::invalid_argument("duet: parameter 'fusion': expected global, local, avg or dynamic, got '" + name + "'");
}

std::vector<Decision> argmax_decisions(const StepScores& s) {
  const auto best = std::get<1>(s.nav_logits.max(1)).to(torch::kCPU);
  std::vector<Decision> out;
  for (int64_t b = 0; b < best.size(0); ++b) out.push_back({best[b].item<int64_t>(), best[b].item<int64_t>() == 0});
  return out;
}

Rollout::Rollout(GlocalTextPathNavCMT model, Sources sources, AgentOptions options, torch::Device device)
    : model_(std::move(model)), sources_(sources), options_(options), device_(device) {
  if (!sources_.views || !sources_.positions) throw std::invalid_argument("duet: the rollout needs view features and positions");
}

void Rollout::reset(const std::vector<EpisodeStart>& starts) {
  episodes_.clear();
  for (const auto& s : starts) {
    Episode e;
    e.scan = s.scan;
    e.viewpoint = s.viewpoint;
    e.view = snap_view_index(s.heading, 0.0);  // newEpisode(heading, elevation 0), discretised
    e.gmap = GraphMap(s.viewpoint);
    e.paths = {{s.viewpoint}};
    episodes_.push_back(std::move(e));
  }
}

void Rollout::set_text(int i, const std::vector<int64_t>& ids) {
  if (ids.empty()) throw std::invalid_argument("duet: an empty text");
  auto txt = torch::tensor(ids, torch::kLong).unsqueeze(0).to(device_);
  episodes_.at(i).txt_embeds = model_->forward_text(txt, torch::ones_like(txt, torch::kBool));
}

void Rollout::observe(Episode& e, const mic::Observation& obs) {
  if (obs.scan != e.scan || obs.viewpoint != e.viewpoint)
    throw std::logic_error("duet: observed " + obs.scan + "/" + obs.viewpoint + ", the agent expected " + e.scan + "/" +
                           e.viewpoint);
  const Position& here = sources_.positions->at(e.scan, e.viewpoint);
  std::vector<std::string> names;
  std::vector<Position> positions;
  for (const auto& c : obs.candidates) {
    names.push_back(c.viewpoint);
    positions.push_back(sources_.positions->at(e.scan, c.viewpoint));
  }
  e.candidates = make_candidates(here, names, positions, e.view);
  e.gmap.update_graph(e.viewpoint, here, e.candidates);
  auto& ids = e.point_ids[e.viewpoint];
  for (const auto& c : e.candidates) ids[c.viewpoint] = c.point_id;
  e.gmap.set_step_id(e.viewpoint, e.t + 1);
}

struct Rollout::Panorama {
  PanoramaInput in;
  std::vector<std::vector<std::string>> cand_vpids;
  std::vector<int64_t> view_lens, obj_lens;
};

// _panorama_feature_variable: candidate views first (the view of each
// candidate's pointId with the candidate's angle feature), then the other
// views in order (their angle to the agent's view); box features [1, 1, 1];
// then the objects (at most max_objects) with their location features.
Rollout::Panorama Rollout::panorama_inputs(const std::vector<int>& rows) {
  const int A = options_.angle_feat_size, D = options_.image_feat_size, L = A + 3;
  Panorama p;
  std::vector<torch::Tensor> views, objects, locs, types;
  int64_t max_objects_here = 0;
  for (int r : rows) {
    Episode& e = episodes_[r];
    const auto feats = sources_.views->get(e.scan, e.viewpoint);
    std::vector<float> img, loc;
    std::vector<int64_t> nav_types;
    std::vector<bool> used(36, false);
    std::vector<std::string> cand_vpids;
    auto add_view = [&](int ix, const float* angle) {
      img.insert(img.end(), feats->row(ix), feats->row(ix) + D);
      loc.insert(loc.end(), angle, angle + A);
      loc.insert(loc.end(), {1.f, 1.f, 1.f});
    };
    std::vector<float> angle(A);
    for (const auto& c : e.candidates) {
      angle_feature(c.heading, c.elevation, A, angle.data());
      add_view(c.point_id, angle.data());
      nav_types.push_back(1);
      cand_vpids.push_back(c.viewpoint);
      used[c.point_id] = true;
    }
    for (int ix = 0; ix < 36; ++ix) {
      if (used[ix]) continue;
      view_angle_feature(e.view, ix, A, angle.data());
      add_view(ix, angle.data());
      nav_types.push_back(0);
    }
    const int64_t n_views = static_cast<int64_t>(nav_types.size());
    std::vector<float> obj;
    e.obj_ids.clear();
    if (sources_.objects && sources_.objects->contains(e.scan, e.viewpoint)) {
      const auto o = sources_.objects->get(e.scan, e.viewpoint);
      const int n = std::min(o->features.rows, options_.max_objects);
      const int width = std::min(o->features.cols, options_.obj_feat_size);
      if (n > 0 && width != options_.obj_feat_size)
        throw std::runtime_error("duet: object features of " + e.scan + "_" + e.viewpoint + " have " +
                                 std::to_string(o->features.cols) + " columns, the model reads obj_feat_size " +
                                 std::to_string(options_.obj_feat_size));
      std::vector<float> row_loc(L);
      for (int k = 0; k < n; ++k) {
        obj.insert(obj.end(), o->features.row(k), o->features.row(k) + width);
        object_location_feature(o->directions[k], o->sizes[k], view_heading(e.view), view_elevation(e.view), A,
                                row_loc.data());
        loc.insert(loc.end(), row_loc.begin(), row_loc.end());
        nav_types.push_back(2);
        e.obj_ids.push_back(o->obj_ids[k]);
      }
    }
    const int64_t n_objects = static_cast<int64_t>(e.obj_ids.size());
    max_objects_here = std::max(max_objects_here, n_objects);
    views.push_back(floats(std::move(img), {n_views, D}));
    objects.push_back(floats(std::move(obj), {n_objects, options_.obj_feat_size}));
    locs.push_back(floats(std::move(loc), {n_views + n_objects, L}));
    types.push_back(torch::tensor(nav_types, torch::kLong));
    p.cand_vpids.push_back(std::move(cand_vpids));
    p.view_lens.push_back(n_views);
    p.obj_lens.push_back(n_objects);
  }
  p.in.view_img_fts = pad_rows(views).to(device_);
  if (max_objects_here > 0) p.in.obj_img_fts = pad_rows(objects).to(device_);
  if (options_.feat_dropout > 0 && model_->is_training()) {  // on the padded tensors, as DUET
    p.in.view_img_fts = torch::dropout(p.in.view_img_fts, options_.feat_dropout, true);
    if (p.in.obj_img_fts.defined()) p.in.obj_img_fts = torch::dropout(p.in.obj_img_fts, options_.feat_dropout, true);
  }
  p.in.loc_fts = pad_rows(locs).to(device_);
  p.in.nav_types = pad_rows(types).to(device_);
  p.in.view_lens = torch::tensor(p.view_lens, torch::kLong).to(device_);
  p.in.obj_lens = torch::tensor(p.obj_lens, torch::kLong).to(device_);
  return p;
}

// _nav_gmap_variable: [stop] + visited + unvisited nodes (enc_full_graph) or
// [stop] + unvisited, with embeddings, step ids, position features relative
// to the agent and pair distances on the map.
void Rollout::gmap_inputs(const std::vector<int>& rows, NavigationInput& in, std::vector<bool>& no_vp_left) {
  const int64_t H = model_->config().hidden_size;
  std::vector<torch::Tensor> embeds, steps, pos, visited_masks, dists;
  std::vector<int64_t> lens;
  for (int r : rows) {
    const Episode& e = episodes_[r];
    const GraphMap& g = e.gmap;
    std::vector<std::string> visited, unvisited;
    for (const auto& vp : g.nodes()) (g.graph().visited(vp) ? visited : unvisited).push_back(vp);
    no_vp_left.push_back(unvisited.empty());
    std::vector<std::string> vpids{""};
    std::vector<uint8_t> visited_mask{0};
    if (options_.enc_full_graph) vpids.insert(vpids.end(), visited.begin(), visited.end());
    visited_mask.resize(vpids.size(), options_.enc_full_graph ? 1 : 0);
    visited_mask[0] = 0;
    vpids.insert(vpids.end(), unvisited.begin(), unvisited.end());
    visited_mask.resize(vpids.size(), 0);
    const int64_t n = static_cast<int64_t>(vpids.size());

    std::vector<torch::Tensor> node_embeds{torch::zeros({H}, torch::TensorOptions().device(device_))};
    std::vector<int64_t> step_ids{0};
    for (int64_t j = 1; j < n; ++j) {
      node_embeds.push_back(g.node_embed(vpids[j]));
      step_ids.push_back(g.step_id(vpids[j]));
    }
    std::vector<float> pair(n * n, 0.f);
    for (int64_t a = 1; a < n; ++a)
      for (int64_t b = a + 1; b < n; ++b)
        pair[a * n + b] = pair[b * n + a] = static_cast<float>(g.graph().distance(vpids[a], vpids[b]));
    embeds.push_back(torch::stack(node_embeds, 0));
    steps.push_back(torch::tensor(step_ids, torch::kLong));
    pos.push_back(floats(g.pos_fts(e.viewpoint, vpids, view_heading(e.view), view_elevation(e.view)), {n, 7}));
    visited_masks.push_back(torch::tensor(std::vector<int64_t>(visited_mask.begin(), visited_mask.end())).to(torch::kBool));
    dists.push_back(floats(std::move(pair), {n, n}));
    lens.push_back(n);
    in.gmap_vpids.push_back(std::move(vpids));
  }
  const int64_t G = *std::max_element(lens.begin(), lens.end());
  auto pair_dists = torch::zeros({static_cast<int64_t>(rows.size()), G, G});
  for (std::size_t b = 0; b < rows.size(); ++b)
    pair_dists[static_cast<int64_t>(b)].narrow(0, 0, lens[b]).narrow(1, 0, lens[b]).copy_(dists[b]);
  in.gmap_img_embeds = pad_rows(embeds);
  in.gmap_step_ids = pad_rows(steps).to(device_);
  in.gmap_pos_fts = pad_rows(pos).to(device_);
  in.gmap_visited_masks = pad_rows(visited_masks).to(device_);
  in.gmap_masks = seq_masks(lens, device_);
  in.gmap_pair_dists = pair_dists.to(device_);
}

// _nav_vp_variable: [stop] + the panorama's tokens; position features: the
// start node's in the first 7 columns of every token, each candidate's in the
// last 7 of its token.
void Rollout::vp_inputs(const std::vector<int>& rows, const Panorama& pano, const torch::Tensor& pano_embeds,
                        NavigationInput& in) {
  const int64_t B = static_cast<int64_t>(rows.size());
  in.vp_img_embeds = torch::cat({torch::zeros_like(pano_embeds.narrow(1, 0, 1)), pano_embeds}, 1);
  const int64_t T = in.vp_img_embeds.size(1);
  std::vector<torch::Tensor> pos;
  for (std::size_t b = 0; b < rows.size(); ++b) {
    const Episode& e = episodes_[rows[b]];
    const double h = view_heading(e.view), el = view_elevation(e.view);
    const auto cand = e.gmap.pos_fts(e.viewpoint, pano.cand_vpids[b], h, el);
    const auto start = e.gmap.pos_fts(e.viewpoint, {e.gmap.start_vp()}, h, el);
    std::vector<float> v(T * 14, 0.f);
    for (int64_t t = 0; t < T; ++t) std::copy(start.begin(), start.end(), v.begin() + t * 14);
    for (std::size_t j = 0; j < pano.cand_vpids[b].size(); ++j)
      std::copy(cand.begin() + j * 7, cand.begin() + (j + 1) * 7, v.begin() + (j + 1) * 14 + 7);
    pos.push_back(floats(std::move(v), {T, 14}));
  }
  in.vp_pos_fts = pad_rows(pos).to(device_);
  const auto ones = torch::ones({B, 1}, torch::TensorOptions().dtype(torch::kBool).device(device_));
  in.vp_nav_masks = torch::cat({ones, pano.in.nav_types == 1}, 1);
  in.vp_obj_masks = torch::cat({ones.logical_not(), pano.in.nav_types == 2}, 1);
  std::vector<int64_t> lens;
  for (std::size_t b = 0; b < rows.size(); ++b) lens.push_back(pano.view_lens[b] + pano.obj_lens[b] + 1);
  in.vp_masks = seq_masks(lens, device_);
  for (const auto& c : pano.cand_vpids) {
    std::vector<std::string> ids{""};
    ids.insert(ids.end(), c.begin(), c.end());
    in.vp_cand_vpids.push_back(std::move(ids));
  }
}

StepScores Rollout::forward(const std::vector<const mic::Observation*>& obs) {
  StepScores s;
  for (int i = 0; i < size(); ++i)
    if (!episodes_[i].ended) {
      if (!obs.at(i)) throw std::invalid_argument("duet: no observation for running episode " + std::to_string(i));
      if (!episodes_[i].txt_embeds.defined()) throw std::logic_error("duet: episode " + std::to_string(i) + " has no text");
      observe(episodes_[i], *obs[i]);
      s.rows.push_back(i);
    }
  if (s.rows.empty()) throw std::logic_error("duet: forward with every episode ended");

  Panorama pano = panorama_inputs(s.rows);
  const PanoramaOutput po = model_->forward_panorama(pano.in);
  const auto m = po.masks.unsqueeze(2).to(po.embeds.dtype());
  const auto avg = (po.embeds * m).sum(1) / m.sum(1);
  for (std::size_t b = 0; b < s.rows.size(); ++b) {
    Episode& e = episodes_[s.rows[b]];
    e.gmap.update_node_embed(e.viewpoint, avg[static_cast<int64_t>(b)], true);
    for (std::size_t j = 0; j < pano.cand_vpids[b].size(); ++j)
      if (!e.gmap.graph().visited(pano.cand_vpids[b][j]))
        e.gmap.update_node_embed(pano.cand_vpids[b][j], po.embeds[static_cast<int64_t>(b)][static_cast<int64_t>(j)], false);
  }

  gmap_inputs(s.rows, s.inputs, s.no_vp_left);
  vp_inputs(s.rows, pano, po.embeds, s.inputs);
  std::vector<torch::Tensor> txt;
  std::vector<int64_t> txt_lens;
  for (int r : s.rows) {
    txt.push_back(episodes_[r].txt_embeds[0]);
    txt_lens.push_back(episodes_[r].txt_embeds.size(1));
  }
  s.inputs.txt_embeds = pad_rows(txt);
  s.inputs.txt_masks = seq_masks(txt_lens, device_);
  s.outputs = model_->forward_navigation(s.inputs);

  const bool local = options_.fusion == Fusion::Local;
  s.nav_logits = local ? s.outputs.local_logits
                       : options_.fusion == Fusion::Global ? s.outputs.global_logits : s.outputs.fused_logits;
  s.nav_vpids = local ? s.inputs.vp_cand_vpids : s.inputs.gmap_vpids;
  s.nav_probs = torch::softmax(s.nav_logits, 1);
  const auto stop_probs = s.nav_probs.select(1, 0).detach().to(torch::kCPU, torch::kDouble);
  for (std::size_t b = 0; b < s.rows.size(); ++b) {
    Episode& e = episodes_[s.rows[b]];
    StopScore score;
    score.stop = stop_probs[static_cast<int64_t>(b)].item<double>();
    if (!e.obj_ids.empty() && s.outputs.obj_logits.defined()) {
      const auto logits = s.outputs.obj_logits[static_cast<int64_t>(b)].narrow(
          0, pano.view_lens[b] + 1, s.outputs.obj_logits.size(1) - pano.view_lens[b] - 1);
      const int64_t k = logits.argmax().item<int64_t>();
      if (k < static_cast<int64_t>(e.obj_ids.size())) {
        score.obj_id = e.obj_ids[k];
        score.has_object = true;
      }
    }
    e.gmap.set_stop_score(e.viewpoint, score);
    s.view_lens.push_back(static_cast<int>(pano.view_lens[b]));
    s.obj_ids.push_back(e.obj_ids);
  }
  return s;
}

std::vector<mic::Action> Rollout::act(const StepScores& s, const std::vector<Decision>& decisions) {
  if (decisions.size() != s.rows.size()) throw std::invalid_argument("duet: one decision per running episode expected");
  std::vector<mic::Action> actions;
  for (std::size_t b = 0; b < s.rows.size(); ++b) {
    Episode& e = episodes_[s.rows[b]];
    const Decision& d = decisions[b];
    const bool last_step = e.t == options_.max_action_len - 1;
    e.t += 1;
    if (d.stop || s.no_vp_left[b] || last_step) {
      StopScore score;
      const std::string best = e.gmap.best_stop_node(&score);
      if (!best.empty() && best != e.viewpoint) e.paths.push_back(e.gmap.graph().path(e.viewpoint, best));
      e.ended = true;
      actions.push_back(mic::Action::stop_at(best, score.obj_id));
      continue;
    }
    const std::string& target = s.nav_vpids[b].at(static_cast<std::size_t>(d.index));
    if (target.empty()) {  // DUET: index 0 without a stop decision is None: the episode ends, no return, no object
      e.ended = true;
      actions.push_back(mic::Action::stop(-1));
      continue;
    }
    std::vector<std::string> path = e.gmap.graph().path(e.viewpoint, target);
    const std::string& prev = path.size() == 1 ? e.viewpoint : path[path.size() - 2];
    // make_equiv_action: the new heading/elevation is that of the view of
    // `prev` that faced the target.
    auto from = e.point_ids.find(prev);
    if (from == e.point_ids.end() || !from->second.count(target))
      throw std::logic_error("duet: no pointId for " + target + " seen from " + prev);
    e.view = from->second.at(target);
    e.paths.push_back(std::move(path));
    e.viewpoint = target;
    actions.push_back(mic::Action::move(target));
  }
  return actions;
}

}  // namespace mic_duet
