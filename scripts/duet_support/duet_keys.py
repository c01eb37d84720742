"""DUET's model configuration and the state_dict keys (with shapes) of its
GlocalTextPathNavCMT for a configuration, written from vilmodel.py's module
layout (scripts/duet_parity.py checks them against DUET's own model)."""
import json

# get_vlnbert_models() builds the fine-tuning config from bert-base-uncased's
# and the run's arguments; these are the values DUET's REVERIE script gives
# (map_nav_src/scripts/run_reverie.sh), in reverie_obj_model_config.json's layout.
REVERIE_FINETUNE = {
    "hidden_size": 768, "num_attention_heads": 12, "intermediate_size": 3072, "hidden_act": "gelu",
    "layer_norm_eps": 1e-12, "hidden_dropout_prob": 0.1, "attention_probs_dropout_prob": 0.1,
    "vocab_size": 30522, "type_vocab_size": 2, "max_position_embeddings": 512,
    "image_feat_size": 768, "angle_feat_size": 4, "obj_feat_size": 768,
    "num_l_layers": 9, "num_pano_layers": 2, "num_x_layers": 4,
    "graph_sprels": True, "glocal_fuse": True,
}


def finetune_config(config):
    """The overrides get_vlnbert_models() applies whatever the JSON says."""
    config = dict(config)
    config.update(max_action_steps=100, use_lang2visn_attn=False, obj_loc_size=3,
                  output_attentions=True, pred_head_dropout_prob=0.1)
    config.setdefault("update_lang_bert", not config.get("fix_lang_embedding", False))
    for key in ("fix_lang_embedding", "fix_pano_embedding", "fix_local_branch"):
        config.setdefault(key, False)
    return config


def load_config(path=None):
    if path is None:
        return finetune_config(REVERIE_FINETUNE)
    with open(path) as f:
        return finetune_config(json.load(f))


def _linear(prefix, n_out, n_in):
    return {prefix + ".weight": [n_out, n_in], prefix + ".bias": [n_out]}


def _norm(prefix, n):
    return {prefix + ".weight": [n], prefix + ".bias": [n]}


def _attention(prefix, heads_name, h):
    keys = {}
    for name in ("query", "key", "value"):
        keys.update(_linear(f"{prefix}.{heads_name}.{name}", h, h))
    keys.update(_linear(prefix + ".output.dense", h, h))
    keys.update(_norm(prefix + ".output.LayerNorm", h))
    return keys


def _ffn(inter, output, h, i):
    keys = _linear(inter + ".dense", i, h)
    keys.update(_linear(output + ".dense", h, i))
    keys.update(_norm(output + ".LayerNorm", h))
    return keys


def _crossmodal(prefix, c):
    h, i = c["hidden_size"], c["intermediate_size"]
    keys = {}
    for n in range(c["num_x_layers"]):
        p = f"{prefix}.x_layers.{n}"
        if c["use_lang2visn_attn"]:
            keys.update(_attention(p + ".lang_self_att", "self", h))
            keys.update(_ffn(p + ".lang_inter", p + ".lang_output", h, i))
        keys.update(_attention(p + ".visn_self_att", "self", h))
        keys.update(_ffn(p + ".visn_inter", p + ".visn_output", h, i))
        keys.update(_attention(p + ".visual_attention", "att", h))
    return keys


def _cls(prefix, h, n_in):
    keys = _linear(prefix + ".net.0", h, n_in)
    keys.update(_norm(prefix + ".net.2", h))
    keys.update(_linear(prefix + ".net.3", 1, h))
    return keys


def expected_keys(c):
    """{key: shape} of GlocalTextPathNavCMT's state_dict for config `c` (finetune_config's)."""
    h, i, a = c["hidden_size"], c["intermediate_size"], c["angle_feat_size"]
    keys = {"embeddings.word_embeddings.weight": [c["vocab_size"], h],
            "embeddings.position_embeddings.weight": [c["max_position_embeddings"], h],
            "embeddings.token_type_embeddings.weight": [c["type_vocab_size"], h]}
    keys.update(_norm("embeddings.LayerNorm", h))
    for n in range(c["num_l_layers"]):
        p = f"lang_encoder.layer.{n}"
        keys.update(_attention(p + ".attention", "self", h))
        keys.update(_ffn(p + ".intermediate", p + ".output", h, i))
    keys.update(_linear("img_embeddings.img_linear", h, c["image_feat_size"]))
    keys.update(_norm("img_embeddings.img_layer_norm", h))
    keys.update(_linear("img_embeddings.loc_linear", h, a + 3))
    keys.update(_norm("img_embeddings.loc_layer_norm", h))
    if c["obj_feat_size"] > 0 and c["obj_feat_size"] != c["image_feat_size"]:
        keys.update(_linear("img_embeddings.obj_linear", h, c["obj_feat_size"]))
        keys.update(_norm("img_embeddings.obj_layer_norm", h))
    keys["img_embeddings.nav_type_embedding.weight"] = [3, h]
    keys.update(_norm("img_embeddings.layer_norm", h))
    if c["num_pano_layers"] > 0:
        for n in range(c["num_pano_layers"]):
            p = f"img_embeddings.pano_encoder.layers.{n}"
            keys[p + ".self_attn.in_proj_weight"] = [3 * h, h]
            keys[p + ".self_attn.in_proj_bias"] = [3 * h]
            keys.update(_linear(p + ".self_attn.out_proj", h, h))
            keys.update(_linear(p + ".linear1", i, h))
            keys.update(_linear(p + ".linear2", h, i))
            keys.update(_norm(p + ".norm1", h))
            keys.update(_norm(p + ".norm2", h))
        keys.update(_norm("img_embeddings.pano_encoder.norm", h))
    keys.update(_linear("local_encoder.vp_pos_embeddings.0", h, 2 * a + 6))
    keys.update(_norm("local_encoder.vp_pos_embeddings.1", h))
    keys.update(_crossmodal("local_encoder.encoder", c))
    keys.update(_linear("global_encoder.gmap_pos_embeddings.0", h, a + 3))
    keys.update(_norm("global_encoder.gmap_pos_embeddings.1", h))
    keys["global_encoder.gmap_step_embeddings.weight"] = [c["max_action_steps"], h]
    keys.update(_crossmodal("global_encoder.encoder", c))
    if c["graph_sprels"]:
        keys.update(_linear("global_encoder.sprel_linear", 1, 1))
    keys.update(_cls("global_sap_head", h, h))
    keys.update(_cls("local_sap_head", h, h))
    if c["glocal_fuse"]:
        keys.update(_cls("sap_fuse_linear", h, 2 * h))
    if c["obj_feat_size"] > 0:
        keys.update(_cls("og_head", h, h))
    return keys
