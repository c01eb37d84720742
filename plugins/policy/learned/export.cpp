#include "export.hpp"

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include "mic/base/io.hpp"

namespace mic_learned {

namespace {

// libtorch's F::linear (addmm for 2-D inputs, else matmul + bias), eval-mode
// MultiheadAttention (the self-attention and the key-is-value paths of
// F::multi_head_attention_forward) and post-norm ReLU Transformer layers.
// ${SCALE} is 1 / sqrt(head_dim) as libtorch computes it; ${HEADS} the heads.
const char* kLayers = R"(
def _linear(self, x: Tensor, w: Tensor, b: Tensor) -> Tensor:
    if x.dim() == 2:
        return torch.addmm(b, x, w.t())
    out = x.matmul(w.t())
    out += b
    return out

def _norm(self, x: Tensor, w: Tensor, b: Tensor) -> Tensor:
    return torch.layer_norm(x, [x.size(-1)], w, b, 1e-05, True)

def _unit(self, x: Tensor) -> Tensor:
    return x / x.norm(2.0, [-1], True).clamp_min(1e-12).expand_as(x)

def _attend(self, q: Tensor, k: Tensor, v: Tensor, ow: Tensor, ob: Tensor, pad: Tensor) -> Tensor:
    tgt_len = q.size(0)
    bsz = q.size(1)
    embed_dim = q.size(2)
    head_dim = embed_dim // ${HEADS}
    q = q * ${SCALE}
    q = q.contiguous().view([tgt_len, bsz * ${HEADS}, head_dim]).transpose(0, 1)
    k = k.contiguous().view([-1, bsz * ${HEADS}, head_dim]).transpose(0, 1)
    v = v.contiguous().view([-1, bsz * ${HEADS}, head_dim]).transpose(0, 1)
    src_len = k.size(1)
    weights = torch.bmm(q, k.transpose(1, 2))
    weights = weights.view([bsz, ${HEADS}, tgt_len, src_len])
    weights = weights.masked_fill(pad.unsqueeze(1).unsqueeze(2), float("-inf"))
    weights = weights.view([bsz * ${HEADS}, tgt_len, src_len])
    weights = torch.softmax(weights, -1)
    out = torch.bmm(weights, v)
    out = out.transpose(0, 1).contiguous().view([tgt_len, bsz, embed_dim])
    return self._linear(out, ow, ob)

def _self_attention(self, x: Tensor, w: Tensor, b: Tensor, ow: Tensor, ob: Tensor, pad: Tensor) -> Tensor:
    qkv = self._linear(x, w, b).chunk(3, -1)
    return self._attend(qkv[0], qkv[1], qkv[2], ow, ob, pad)

def _cross_attention(self, x: Tensor, memory: Tensor, w: Tensor, b: Tensor, ow: Tensor, ob: Tensor, pad: Tensor) -> Tensor:
    d = x.size(2)
    q = self._linear(x, w[0:d], b[0:d])
    kv = self._linear(memory, w[d:], b[d:]).chunk(2, -1)
    return self._attend(q, kv[0], kv[1], ow, ob, pad)

def _mlp(self, x: Tensor, w1: Tensor, b1: Tensor, w2: Tensor, b2: Tensor) -> Tensor:
    return self._linear(torch.relu(self._linear(x, w1, b1)), w2, b2)
)";

// One encoder layer (${P}: its parameters' prefix).
const char* kEncoderLayer = R"(
def _${NAME}(self, x: Tensor, pad: Tensor) -> Tensor:
    a = self._self_attention(x, self.${P}self_attn__in_proj_weight, self.${P}self_attn__in_proj_bias,
                             self.${P}self_attn__out_proj__weight, self.${P}self_attn__out_proj__bias, pad)
    x = self._norm(x + a, self.${P}norm1__weight, self.${P}norm1__bias)
    f = self._mlp(x, self.${P}linear1__weight, self.${P}linear1__bias, self.${P}linear2__weight, self.${P}linear2__bias)
    return self._norm(x + f, self.${P}norm2__weight, self.${P}norm2__bias)
)";

const char* kDecoderLayer = R"(
def _${NAME}(self, x: Tensor, memory: Tensor, pad: Tensor, memory_pad: Tensor) -> Tensor:
    a = self._self_attention(x, self.${P}self_attn__in_proj_weight, self.${P}self_attn__in_proj_bias,
                             self.${P}self_attn__out_proj__weight, self.${P}self_attn__out_proj__bias, pad)
    x = self._norm(x + a, self.${P}norm1__weight, self.${P}norm1__bias)
    a = self._cross_attention(x, memory, self.${P}multihead_attn__in_proj_weight, self.${P}multihead_attn__in_proj_bias,
                              self.${P}multihead_attn__out_proj__weight, self.${P}multihead_attn__out_proj__bias, memory_pad)
    x = self._norm(x + a, self.${P}norm2__weight, self.${P}norm2__bias)
    f = self._mlp(x, self.${P}linear1__weight, self.${P}linear1__bias, self.${P}linear2__weight, self.${P}linear2__bias)
    return self._norm(x + f, self.${P}norm3__weight, self.${P}norm3__bias)
)";

// PolicyNetImpl::forward (model.cpp), line for line. ${TEXT_LAYERS} and
// ${CROSS_LAYERS} are the layer calls, ${CUES_*} the cue terms (empty
// without cues), ${ATT_SCALE} sqrt(d_model), ${MAX_TEXT} the position cap.
const char* kForward = R"(
def _embed(self, table: Tensor, ids: Tensor) -> Tensor:
    return torch.embedding(table, ids, -1, False, False)

def _labels(self, index: Tensor, feats: Tensor, t_unit: Tensor, t_gate: Tensor, t_segment: Tensor, t_hidden: Tensor,
            t_pad: Tensor, l_unit: Tensor, l_token: Tensor, l_query: Tensor) -> Tuple[Tensor, Tensor]:
    B = index.size(0)
    X = index.size(1)
    flat = index.reshape([-1])
    cos = torch.bmm(l_unit.index_select(0, flat).view([B, X, -1]), t_unit.transpose(1, 2))
    cos = cos * t_gate.unsqueeze(1)
    match: List[Tensor] = []
    for s in range(3):
        outside = (t_segment != s).unsqueeze(1)
        best = cos.masked_fill(outside, -2.0).amax(-1)
        match.append(torch.where(best < -1.5, torch.zeros_like(best), best))
    att = torch.bmm(l_query.index_select(0, flat).view([B, X, -1]), t_hidden.transpose(1, 2)) / ${ATT_SCALE}
    match.append(att.masked_fill(t_pad.unsqueeze(1), -1e4).amax(-1))
    m = torch.stack(match, -1)
    token = l_token.index_select(0, flat).view([B, X, -1]) + self._linear(torch.cat([feats, m], -1),
                                                                        self.label_feat_proj__weight, self.label_feat_proj__bias)
    return token, m

def forward(self, b: Dict[str, Tensor]) -> Tuple[Tensor, Tensor, Tensor]:
    text = b["text"]
    L = text.size(1)
    raw = self._embed(self.words__weight, text)
    pos = torch.arange(L, device=text.device).clamp_max(${MAX_TEXT}).unsqueeze(0)
    x = self._norm(self._linear(raw, self.word_proj__weight, self.word_proj__bias) + self._embed(self.positions__weight, pos)
                   + self._embed(self.segments__weight, b["segment"]), self.text_norm__weight, self.text_norm__bias)
    text_pad = b["text_pad"]
    h = x.transpose(0, 1)
${TEXT_LAYERS}
    hidden = h.transpose(0, 1)
    unit = self._unit(raw)
    gate = torch.sigmoid(self._embed(self.word_gate__weight, text)).squeeze(-1)
    special = (text == 1).logical_or(text == 2).logical_or(text_pad)
    row = b["text_row"]
    t_hidden = hidden.index_select(0, row)
    t_unit = unit.index_select(0, row)
    t_gate = gate.index_select(0, row)
    t_segment = b["segment"].masked_fill(special, -1).index_select(0, row)
    t_pad = text_pad.index_select(0, row)

    vec = torch.embedding_bag(self.words__weight, b["label_table"].reshape([-1]),
                              torch.arange(0, b["label_table"].numel(), b["label_table"].size(1),
                                           device=text.device),
                              False, 1, False, None, False, 0)[0]
    l_unit = self._unit(vec)
    l_token = self._linear(vec, self.label_proj__weight, self.label_proj__bias)
    l_query = self._linear(vec, self.label_query__weight, self.label_query__bias)

    node_type = b["node_type"]
    B = node_type.size(0)
    N = node_type.size(1)
    label_pad = b["label_pad"]
    R = label_pad.size(1)
    tokens, match = self._labels(b["label_index"], b["label_feats"], t_unit, t_gate, t_segment, t_hidden, t_pad,
                                 l_unit, l_token, l_query)
    owner = b["label_owner"]
    owns = (owner.unsqueeze(1) == torch.arange(N, device=owner.device).view([1, N, 1])).logical_and(
        label_pad.logical_not().unsqueeze(1))
    score = self._linear(tokens, self.pool_score__weight, self.pool_score__bias).squeeze(-1).unsqueeze(1).expand(
        [B, N, R]).masked_fill(owns.logical_not(), -1e9)
    weight = torch.softmax(score, -1) * owns.float()
    pooled = torch.bmm(weight, tokens)
    best = match.unsqueeze(1).masked_fill(owns.logical_not().unsqueeze(-1), -1e9).amax(2)
    best = torch.where(best < -1e8, torch.zeros_like(best), best)
    room, room_match = self._labels(b["room_index"], b["room_feats"], t_unit, t_gate, t_segment, t_hidden, t_pad,
                                    l_unit, l_token, l_query)
    has_room = b["room_pad"].logical_not().unsqueeze(-1).float()
    node_in = (self._embed(self.node_types__weight, node_type)
               + self._linear(b["node_geometry"], self.node_geometry_proj__weight, self.node_geometry_proj__bias)
               + pooled + room * has_room
               + self._linear(torch.cat([best, room_match * has_room], -1), self.node_match_proj__weight,
                              self.node_match_proj__bias))
${CUES_NODE}
    memory = t_hidden.transpose(0, 1)
    nodes = self._norm(node_in, self.node_norm__weight, self.node_norm__bias).transpose(0, 1)
${CROSS_LAYERS}
    nodes = nodes.transpose(0, 1)
    actions = self._mlp(nodes, self.action_head__0__weight, self.action_head__0__bias, self.action_head__2__weight,
                        self.action_head__2__bias).squeeze(-1)
${CUES_ACTIONS}
    actions = actions.masked_fill(b["selectable"].logical_not(), float("-inf"))
    d = nodes.size(2)
    current = nodes.gather(1, b["current"].view([-1, 1, 1]).expand([-1, 1, d])).squeeze(1)
    progress = self._mlp(current, self.progress_head__0__weight, self.progress_head__0__bias,
                         self.progress_head__2__weight, self.progress_head__2__bias).squeeze(-1)

    names, name_match = self._labels(b["object_index"], b["object_feats"], t_unit, t_gate, t_segment, t_hidden, t_pad,
                                     l_unit, l_token, l_query)
    has_name = b["object_name_pad"].logical_not().unsqueeze(-1).float()
    object_in = self._linear(b["object_geometry"], self.object_geometry_proj__weight,
                             self.object_geometry_proj__bias) + names * has_name
    objects = self._norm(object_in, self.object_norm__weight, self.object_norm__bias).transpose(0, 1)
    attended = self._cross_attention(objects, memory, self.object_attention__in_proj_weight,
                                     self.object_attention__in_proj_bias, self.object_attention__out_proj__weight,
                                     self.object_attention__out_proj__bias, t_pad)
    state = nodes.select(1, 0).unsqueeze(0).expand_as(objects)
    scored = self._mlp(torch.cat([objects + attended, state], -1), self.object_head__0__weight, self.object_head__0__bias,
                       self.object_head__2__weight, self.object_head__2__bias)
    objects_scored = scored.squeeze(-1).transpose(0, 1)
${CUES_OBJECTS}
    return actions, objects_scored.masked_fill(b["object_pad"], float("-inf")), progress
)";

const char* kCuesNode = R"(    node_in = node_in + self._linear(b["node_cues"], self.node_cue_proj__weight, self.node_cue_proj__bias))";
const char* kCuesActions = R"(    is_stop = torch.zeros_like(b["selectable"])
    is_stop.select(1, 0).fill_(1)
    cues = b["node_cues"]
    actions = actions + torch.where(is_stop.unsqueeze(-1), self._linear(cues, self.stop_cue__weight, self.stop_cue__bias),
                                    self._linear(cues, self.move_cue__weight, self.move_cue__bias)).squeeze(-1))";
const char* kCuesObjects = R"(    objects_scored = objects_scored + self._linear(b["object_target_match"].unsqueeze(-1), self.object_cue__weight,
                                                   self.object_cue__bias).squeeze(-1))";

std::string replace_all(std::string text, const std::string& key, const std::string& value) {
  const std::string marker = "${" + key + "}";
  for (size_t at = text.find(marker); at != std::string::npos; at = text.find(marker, at + value.size()))
    text.replace(at, marker.size(), value);
  return text;
}

std::string exact(double x) {
  std::ostringstream out;
  out << std::setprecision(17) << x;
  std::string s = out.str();
  if (s.find_first_of(".e") == std::string::npos) s += ".0";  // a float literal
  return s;
}

// A parameter's name as a module attribute ("cross.layers.0.norm1.weight" -> "cross__layers__0__norm1__weight").
std::string flat(const std::string& name) {
  std::string out;
  for (char c : name) out += c == '.' ? std::string("__") : std::string(1, c);
  return out;
}

}  // namespace

torch::jit::Module to_torchscript(const Agent& agent, const ExportSettings& settings) {
  const ModelConfig& c = agent.config;
  if (c.view_dim > 0 || c.object_dim > 0)
    throw std::runtime_error("learned export: the model reads DUET image features (view/object " +
                             std::to_string(c.view_dim) + "/" + std::to_string(c.object_dim) +
                             " wide), which policy/torchscript does not read; export a model trained without them");
  torch::jit::Module m("mic_learned_policy");
  for (const auto& p : agent.net->named_parameters())
    m.register_parameter(flat(p.key()), p.value().detach().to(torch::kCPU).clone(), false);
  std::vector<std::string> words(agent.vocab.words().begin(), agent.vocab.words().end());
  m.register_attribute("mic_contract", c10::StringType::get(), std::string(kExportContract));
  m.register_attribute("vocabulary", c10::ListType::ofStrings(), c10::List<std::string>(words));
  m.register_attribute("oov_buckets", c10::IntType::get(), static_cast<int64_t>(c.oov_buckets));
  m.register_attribute("max_text", c10::IntType::get(), static_cast<int64_t>(c.max_text));
  m.register_attribute("stop_threshold", c10::FloatType::get(), agent.stop.threshold);
  m.register_attribute("object_names", c10::StringType::get(), settings.object_names);
  m.register_attribute("cues", c10::BoolType::get(), c.cues);
  m.register_attribute("codebook", c10::StringType::get(), c.cues ? settings.codebook : std::string());

  const int64_t head_dim = c.d_model / c.heads;
  std::string layers = replace_all(replace_all(kLayers, "HEADS", std::to_string(c.heads)), "SCALE",
                                   exact(1 / std::sqrt(head_dim)));
  std::string text_calls, cross_calls;
  for (int i = 0; i < c.text_layers; ++i) {
    const std::string name = "text_layer_" + std::to_string(i);
    layers += replace_all(replace_all(kEncoderLayer, "NAME", name), "P", "text_encoder__layers__" + std::to_string(i) + "__");
    text_calls += "    h = self._" + name + "(h, text_pad)\n";
  }
  for (int i = 0; i < c.layers; ++i) {
    const std::string name = "cross_layer_" + std::to_string(i);
    layers += replace_all(replace_all(kDecoderLayer, "NAME", name), "P", "cross__layers__" + std::to_string(i) + "__");
    cross_calls += "    nodes = self._" + name + "(nodes, memory, b[\"node_pad\"], t_pad)\n";
  }
  std::string forward = kForward;
  forward = replace_all(forward, "TEXT_LAYERS", text_calls);
  forward = replace_all(forward, "CROSS_LAYERS", cross_calls);
  forward = replace_all(forward, "ATT_SCALE", exact(std::sqrt(double(c.d_model))));
  forward = replace_all(forward, "MAX_TEXT", std::to_string(c.max_text));
  forward = replace_all(forward, "CUES_NODE", c.cues ? kCuesNode : "");
  forward = replace_all(forward, "CUES_ACTIONS", c.cues ? kCuesActions : "");
  forward = replace_all(forward, "CUES_OBJECTS", c.cues ? kCuesObjects : "");
  m.define(layers + forward);
  m.eval();
  return m;
}

ExportSettings export_settings(const std::string& folder) {
  const std::string file = (std::filesystem::path(folder) / "config.json").string();
  const nlohmann::json j = mic::base::read_json(file);
  const nlohmann::json* params = nullptr;
  if (j.contains("config") && j["config"].contains("policy") && j["config"]["policy"].contains("params"))
    params = &j["config"]["policy"]["params"];
  if (!params || !params->is_object())
    throw mic::base::InputError(file, "config.policy.params", "missing; expected the cell's policy parameters");
  ExportSettings s;
  for (auto [key, out] : {std::pair<const char*, std::string*>{"object_names", &s.object_names}, {"codebook", &s.codebook}}) {
    if (!params->contains(key) || !(*params)[key].is_string())
      throw mic::base::InputError(file, std::string("config.policy.params.") + key, "missing; expected a string");
    *out = (*params)[key].get<std::string>();
  }
  return s;
}

}  // namespace mic_learned
