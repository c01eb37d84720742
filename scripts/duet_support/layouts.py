"""DUET's two checkpoint layouts, built from a GlocalTextPathNavCMT state_dict,
for tests and the parity script (what reverie/agent_base.py save() and
pretrain_src's GlocalTextPathCMTPreTraining would have written)."""
import torch


def finetuned(state_dict, data_parallel=False):
    """agent_base.py save(): VLNBert's state_dict ('vln_bert.' + key) with the critic's."""
    prefix = "module.vln_bert." if data_parallel else "vln_bert."
    critic = {"state2value.0.weight": torch.zeros(512, 768), "state2value.0.bias": torch.zeros(512),
              "state2value.3.weight": torch.zeros(1, 512), "state2value.3.bias": torch.zeros(1)}
    return {"vln_bert": {"epoch": 7, "state_dict": {prefix + k: v for k, v in state_dict.items()}, "optimizer": {}},
            "critic": {"epoch": 7, "state_dict": critic, "optimizer": {}}}


def pretraining(state_dict, hidden_size, vocab_size, data_parallel=True):
    """GlocalTextPathCMTPreTraining's state_dict: the encoder under 'bert.', the
    navigation heads at the top, plus what fine-tuning drops: the MLM and
    region heads and, with use_lang2visn_attn (on in pretraining), the
    language-side blocks of every cross-modal layer."""
    out = {}
    for key, value in state_dict.items():
        is_head = key.split(".")[0] in ("global_sap_head", "local_sap_head", "sap_fuse_linear", "og_head")
        out[key if is_head else "bert." + key] = value
        if ".visn_self_att." in key:  # lang_self_att has the same shapes
            out["bert." + key.replace(".visn_self_att.", ".lang_self_att.")] = value.clone()
    out["mlm_head.predictions.transform.dense.weight"] = torch.zeros(hidden_size, hidden_size)
    out["mlm_head.predictions.bias"] = torch.zeros(vocab_size)
    out["image_classifier.net.0.weight"] = torch.zeros(hidden_size, hidden_size)
    if data_parallel:
        out = {"module." + k: v for k, v in out.items()}
    return out
