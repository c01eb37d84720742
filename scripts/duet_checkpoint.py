#!/usr/bin/python3
"""Converts a DUET checkpoint (torch.save) to safetensors with the key names
of DUET's GlocalTextPathNavCMT, which the duet policy loads
(plugins/policy/duet/checkpoint.hpp).

  python3 scripts/duet_checkpoint.py IN.pt OUT.safetensors [--config model_config.json]

Run it with Debian's interpreter (/usr/bin/python3, package python3-torch).
Two layouts are read, as DUET itself reads them:
  * a fine-tuned file (reverie/agent_base.py save(): {'vln_bert': {'state_dict':
    ...}, 'critic': ...}): keys 'vln_bert.<key>', 'module.' removed as load() does;
  * a pretraining file (a plain state_dict of GlocalTextPathCMTPreTraining): what
    get_vlnbert_models() and from_pretrained() make of it: 'module' prefixes
    cut, keys with '_head' or 'sap_fuse' moved under 'bert.', then only the
    keys under 'bert.' are loaded (the prefix removed), and of those only the
    ones the model has (the pretraining heads, the language-side x-layer
    blocks of use_lang2visn_attn, ... are dropped, as DUET drops them).
--config: DUET's model config JSON (pretrain_src/config/reverie_obj_model_config.json
layout) of the checkpoint; without it, DUET's REVERIE fine-tuning sizes.
A key the model needs and the file lacks (DUET would initialise it at
random), an unexpected key of a fine-tuned file, or a wrong shape is an error
naming the key.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
try:
    import torch
except ImportError:
    sys.exit("duet_checkpoint.py: needs torch: run it with Debian's /usr/bin/python3 (apt-get install python3-torch)")
from duet_support import duet_keys, safetensors_io  # noqa: E402


class CheckpointError(Exception):
    pass


def is_finetuned(states):
    return isinstance(states, dict) and isinstance(states.get("vln_bert"), dict) and "state_dict" in states["vln_bert"]


def finetuned_weights(states, path):
    """agent_base.py load(): 'module.' removed, then VLNBert's 'vln_bert.' prefix."""
    out = {}
    for key, value in states["vln_bert"]["state_dict"].items():
        key = key.replace("module.", "")
        if not key.startswith("vln_bert."):
            raise CheckpointError(f"{path}: {key}: a fine-tuned file's keys start with 'vln_bert.' (VLNBert's model)")
        out[key[len("vln_bert."):]] = value
    return out, []


def pretraining_weights(state_dict, expected):
    """get_vlnbert_models() then PreTrainedModel.from_pretrained(state_dict=...)."""
    renamed = {}
    for key, value in state_dict.items():
        if key.startswith("module"):
            key = key[7:]
        if "_head" in key or "sap_fuse" in key:
            key = "bert." + key
        renamed[key] = value
    dropped = []
    # The model has no `bert` attribute and the keys carry the base model
    # prefix: only keys under 'bert.' are loaded, without it.
    if any(k.startswith("bert") for k in renamed):
        dropped = [k for k in renamed if not k.startswith("bert.")]
        renamed = {k[len("bert."):]: v for k, v in renamed.items() if k.startswith("bert.")}
    dropped += [k for k in renamed if k not in expected]
    return {k: v for k, v in renamed.items() if k in expected}, dropped


def convert(in_path, config):
    """{key: float32 tensor} in the model's key order, and the dropped keys."""
    states = torch.load(in_path, map_location="cpu")
    expected = duet_keys.expected_keys(config)
    if is_finetuned(states):
        weights, dropped = finetuned_weights(states, in_path)
        unexpected = [k for k in weights if k not in expected]
        if unexpected:
            raise CheckpointError(f"{in_path}: {unexpected[0]}: unexpected key for this config "
                                  f"({len(unexpected)} in all; is --config the checkpoint's?)")
    elif isinstance(states, dict) and states and all(torch.is_tensor(v) for v in states.values()):
        weights, dropped = pretraining_weights(states, expected)
    else:
        raise CheckpointError(f"{in_path}: neither a DUET fine-tuned file ({{'vln_bert': {{'state_dict': ...}}}}) "
                              "nor a pretraining state_dict")
    out = {}
    for key, shape in expected.items():
        if key not in weights:
            raise CheckpointError(f"{in_path}: {key}: missing (the model expects shape {shape}; "
                                  "DUET would initialise it at random)")
        value = weights[key]
        if list(value.shape) != shape:
            raise CheckpointError(f"{in_path}: {key}: shape {list(value.shape)} in the file, "
                                  f"the model expects {shape}")
        out[key] = value.detach().to(torch.float32).contiguous()
    return out, dropped


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("input", help="DUET checkpoint written by torch.save")
    parser.add_argument("output", help="safetensors file to write")
    parser.add_argument("--config", help="DUET's model config JSON of the checkpoint")
    args = parser.parse_args(argv)
    try:
        config = duet_keys.load_config(args.config)
        weights, dropped = convert(args.input, config)
    except (CheckpointError, OSError) as e:
        sys.exit(f"duet_checkpoint.py: {e}")
    if dropped:
        print(f"dropped {len(dropped)} keys the model does not use, as DUET does:\n  " + "\n  ".join(dropped))
    safetensors_io.write(args.output, weights, {"format": "pt", "source": os.path.basename(args.input)})
    print(f"wrote {args.output}: {len(weights)} tensors")


if __name__ == "__main__":
    main()
