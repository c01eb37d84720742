#include "config.hpp"

#include <nlohmann/json.hpp>

#include "mic/base/io.hpp"

namespace mic_duet {

DuetConfig DuetConfig::from_json_file(const std::string& path) {
  const nlohmann::json j = mic::base::read_json(path);
  if (!j.is_object()) throw mic::base::InputError(path, "", "expected a JSON object (DUET's model config)");
  DuetConfig c;
  auto get_int = [&](const char* key, int& out) {
    const auto& v = j.contains(key) ? j.at(key) : nlohmann::json();
    if (!v.is_number_integer() || v.get<long long>() < 0)
      throw mic::base::InputError(path, key, "missing or not a non-negative integer");
    out = v.get<int>();
  };
  auto get_double = [&](const char* key, double& out) {
    if (!j.contains(key) || !j.at(key).is_number()) throw mic::base::InputError(path, key, "missing or not a number");
    out = j.at(key).get<double>();
  };
  auto get_bool = [&](const char* key, bool& out) {
    if (!j.contains(key) || !j.at(key).is_boolean()) throw mic::base::InputError(path, key, "missing or not a boolean");
    out = j.at(key).get<bool>();
  };
  get_int("hidden_size", c.hidden_size);
  get_int("num_attention_heads", c.num_attention_heads);
  get_int("intermediate_size", c.intermediate_size);
  get_int("num_l_layers", c.num_l_layers);
  get_int("num_pano_layers", c.num_pano_layers);
  get_int("num_x_layers", c.num_x_layers);
  get_int("vocab_size", c.vocab_size);
  get_int("type_vocab_size", c.type_vocab_size);
  get_int("max_position_embeddings", c.max_position_embeddings);
  get_int("image_feat_size", c.image_feat_size);
  get_int("angle_feat_size", c.angle_feat_size);
  get_int("obj_feat_size", c.obj_feat_size);
  get_double("layer_norm_eps", c.layer_norm_eps);
  get_double("hidden_dropout_prob", c.hidden_dropout_prob);
  get_double("attention_probs_dropout_prob", c.attention_probs_dropout_prob);
  get_bool("graph_sprels", c.graph_sprels);
  get_bool("glocal_fuse", c.glocal_fuse);
  if (!j.contains("hidden_act") || !j.at("hidden_act").is_string())
    throw mic::base::InputError(path, "hidden_act", "missing or not a string");
  c.hidden_act = j.at("hidden_act").get<std::string>();
  if (c.hidden_act != "gelu" && c.hidden_act != "relu")
    throw mic::base::InputError(path, "hidden_act", "expected \"gelu\" or \"relu\", not \"" + c.hidden_act + "\"");
  if (c.num_attention_heads == 0 || c.hidden_size % c.num_attention_heads != 0)
    throw mic::base::InputError(path, "num_attention_heads", "must divide hidden_size");
  // The fine-tuning switches are parser.py options, absent from DUET's JSON.
  c.fix_lang_embedding = j.value("fix_lang_embedding", false);
  c.fix_pano_embedding = j.value("fix_pano_embedding", false);
  c.fix_local_branch = j.value("fix_local_branch", false);
  // get_vlnbert_models() sets these whatever the JSON says.
  c.max_action_steps = 100;
  c.use_lang2visn_attn = false;
  return c;
}

}  // namespace mic_duet
