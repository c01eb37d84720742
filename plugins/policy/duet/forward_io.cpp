#include "forward_io.hpp"

#include <cstring>
#include <set>
#include <stdexcept>

#include "mic/formats/safetensors.hpp"

namespace mic_duet {

std::map<std::string, torch::Tensor> read_tensors(const std::string& path) {
  const mic_support::SafetensorsFile file(path);
  std::map<std::string, torch::Tensor> out;
  for (const auto& name : file.names()) {
    const auto& t = file.tensor(name);
    torch::Dtype dtype;
    if (t.dtype == "F32") dtype = torch::kFloat;
    else if (t.dtype == "I64") dtype = torch::kLong;
    else if (t.dtype == "I32") dtype = torch::kInt;
    else if (t.dtype == "BOOL") dtype = torch::kBool;
    else throw std::runtime_error(path + ": " + name + ": dtype " + t.dtype + ", expected F32, I64, I32 or BOOL");
    auto tensor = torch::empty(t.shape, dtype);
    if (t.nbytes) std::memcpy(tensor.data_ptr(), t.data, t.nbytes);
    out.emplace(name, tensor);
  }
  return out;
}

void write_tensors(const std::string& path, const std::map<std::string, torch::Tensor>& tensors) {
  std::vector<mic_support::SafeTensorBytes> raw;
  for (const auto& [name, tensor] : tensors) {
    const auto t = tensor.detach().to(torch::kCPU).contiguous();
    std::string dtype;
    if (t.scalar_type() == torch::kFloat) dtype = "F32";
    else if (t.scalar_type() == torch::kLong) dtype = "I64";
    else if (t.scalar_type() == torch::kBool) dtype = "BOOL";
    else throw std::invalid_argument(path + ": " + name + ": cannot write dtype " + std::string(c10::toString(t.scalar_type())));
    const auto* p = static_cast<const unsigned char*>(t.data_ptr());
    raw.push_back({name, dtype, t.sizes().vec(), std::vector<unsigned char>(p, p + t.nbytes())});
  }
  mic_support::write_safetensors_bytes(path, raw);
}

std::vector<std::vector<std::string>> vpid_lists(const torch::Tensor& ids, const std::string& name) {
  if (ids.dim() != 2 || ids.scalar_type() != torch::kLong)
    throw std::invalid_argument(name + ": expected an int64 B x N tensor of viewpoint ids");
  const auto cpu = ids.to(torch::kCPU);
  const auto a = cpu.accessor<int64_t, 2>();
  std::vector<std::vector<std::string>> lists(ids.size(0));
  for (int64_t i = 0; i < ids.size(0); ++i) {
    for (int64_t j = 0; j < ids.size(1) && a[i][j] != -2; ++j) {
      if (a[i][j] < -1) throw std::invalid_argument(name + ": id " + std::to_string(a[i][j]) + " (expected >= -2)");
      lists[i].push_back(a[i][j] == -1 ? std::string() : std::to_string(a[i][j]));
    }
  }
  return lists;
}

namespace {

struct Inputs {
  const std::map<std::string, torch::Tensor>& named;
  std::set<std::string> used;
  torch::Tensor get(const std::string& name, const char* mode) {
    const auto it = named.find(name);
    if (it == named.end()) throw std::invalid_argument(std::string(mode) + " mode: input " + name + " is missing");
    used.insert(name);
    return it->second;
  }
  torch::Tensor optional(const std::string& name) {
    const auto it = named.find(name);
    if (it == named.end()) return {};
    used.insert(name);
    return it->second;
  }
};

PanoramaInput panorama_input(Inputs& in) {
  const char* mode = "panorama";
  return {in.get("view_img_fts", mode), in.optional("obj_img_fts"), in.get("loc_fts", mode),
          in.get("nav_types", mode),    in.get("view_lens", mode),   in.get("obj_lens", mode)};
}

NavigationInput navigation_inputs(Inputs& in) {
  const char* mode = "navigation";
  NavigationInput n;
  n.txt_embeds = in.get("txt_embeds", mode);
  n.txt_masks = in.get("txt_masks", mode);
  n.gmap_img_embeds = in.get("gmap_img_embeds", mode);
  n.gmap_step_ids = in.get("gmap_step_ids", mode);
  n.gmap_pos_fts = in.get("gmap_pos_fts", mode);
  n.gmap_masks = in.get("gmap_masks", mode);
  n.gmap_pair_dists = in.get("gmap_pair_dists", mode);
  n.gmap_visited_masks = in.get("gmap_visited_masks", mode);
  n.gmap_vpids = vpid_lists(in.get("gmap_vpids", mode), "gmap_vpids");
  n.vp_img_embeds = in.get("vp_img_embeds", mode);
  n.vp_pos_fts = in.get("vp_pos_fts", mode);
  n.vp_masks = in.get("vp_masks", mode);
  n.vp_nav_masks = in.get("vp_nav_masks", mode);
  n.vp_obj_masks = in.optional("vp_obj_masks");
  n.vp_cand_vpids = vpid_lists(in.get("vp_cand_vpids", mode), "vp_cand_vpids");
  return n;
}

}  // namespace

NavigationInput navigation_input(const std::map<std::string, torch::Tensor>& named) {
  Inputs in{named, {}};
  return navigation_inputs(in);
}

std::map<std::string, torch::Tensor> run_modes(GlocalTextPathNavCMT& model,
                                               const std::map<std::string, torch::Tensor>& named) {
  Inputs in{named, {}};
  std::map<std::string, torch::Tensor> out;
  if (named.count("txt_ids"))
    out["txt_embeds"] = model->forward_text(in.get("txt_ids", "language"), in.get("txt_masks", "language"));
  if (named.count("view_img_fts")) {
    const auto pano = model->forward_panorama(panorama_input(in));
    out["pano_embeds"] = pano.embeds;
    out["pano_masks"] = pano.masks;
  }
  if (named.count("gmap_img_embeds")) {
    const auto nav = model->forward_navigation(navigation_inputs(in));
    out["gmap_embeds"] = nav.gmap_embeds;
    out["vp_embeds"] = nav.vp_embeds;
    out["global_logits"] = nav.global_logits;
    out["local_logits"] = nav.local_logits;
    out["fused_logits"] = nav.fused_logits;
    if (nav.obj_logits.defined()) out["obj_logits"] = nav.obj_logits;
  }
  if (out.empty()) throw std::invalid_argument("no mode's inputs (txt_ids, view_img_fts or gmap_img_embeds) given");
  for (const auto& [name, tensor] : named)
    if (!in.used.count(name)) throw std::invalid_argument("input " + name + " is read by no mode");
  return out;
}

void run_episode(GlocalTextPathNavCMT& model, const std::map<std::string, torch::Tensor>& named, int steps) {
  Inputs in{named, {}};
  const auto txt_masks = in.get("txt_masks", "language");
  const auto txt_embeds = model->forward_text(in.get("txt_ids", "language"), txt_masks);
  const PanoramaInput pano = panorama_input(in);
  NavigationInput nav = navigation_inputs(in);
  nav.txt_embeds = txt_embeds;
  nav.txt_memory = model->text_memory(txt_embeds);  // once per instruction, as an agent does
  for (int t = 0; t < steps; ++t) {
    model->forward_panorama(pano);
    model->forward_navigation(nav);
  }
}

}  // namespace mic_duet
