#!/usr/bin/python3
"""Parity of mic's DUET port (plugins/policy/duet) with DUET's own code.

  /usr/bin/python3 scripts/duet_parity.py --duet-repo PATH [--mic-build build] [--config small|full|both]
                                          [--write-fixture DIR] [--seed N]

Builds DUET's GlocalTextPathNavCMT from the user's VLN-DUET checkout
(map_nav_src/models/vilmodel.py; the two `transformers` names it imports come
from scripts/duet_support/transformers, written here), gives it seeded random
weights, writes them in DUET's fine-tuned and pretraining layouts and converts
both with scripts/duet_checkpoint.py, then runs DUET's three forward modes
(language, panorama, navigation) and mic-duet-forward on the same random
batches (episodes of different text lengths, with and without objects,
visited nodes, backtracking candidates) and compares every output. The full
config is the checkout's pretrain_src/config/reverie_obj_model_config.json
with get_vlnbert_models()'s overrides; the small one is a 32-wide model.
Exits 0 only when every output is within 1e-5 (and -inf where DUET's is);
the last line printed is the maximum difference.
--write-fixture DIR: the small config's config, weights, inputs and DUET's
outputs for the C++ test (tests/plugins/policy/duet/fixtures).
"""
import argparse
import contextlib
import io
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
try:
    import torch
except ImportError:
    sys.exit("duet_parity.py: needs torch: run it with Debian's /usr/bin/python3 (apt-get install python3-torch)")
from duet_support import duet_keys, layouts, safetensors_io  # noqa: E402
from duet_support.duet_inputs import navigation_batch, panorama_batch, text_batch, vpid_tensor  # noqa: E402
import duet_checkpoint  # noqa: E402

TOLERANCE = 1e-5
SMALL = {"hidden_size": 32, "num_attention_heads": 2, "intermediate_size": 48, "hidden_act": "gelu",
         "layer_norm_eps": 1e-12, "hidden_dropout_prob": 0.1, "attention_probs_dropout_prob": 0.1,
         "vocab_size": 60, "type_vocab_size": 2, "max_position_embeddings": 40,
         "image_feat_size": 16, "angle_feat_size": 4, "obj_feat_size": 12,
         "num_l_layers": 2, "num_pano_layers": 1, "num_x_layers": 2,
         "graph_sprels": True, "glocal_fuse": True, "initializer_range": 0.02}


def import_duet(repo):
    """DUET's models.vilmodel, with this folder's `transformers` stand-in first on the path."""
    src = os.path.join(repo, "map_nav_src")
    if not os.path.isfile(os.path.join(src, "models", "vilmodel.py")):
        sys.exit(f"duet_parity.py: {repo}: no map_nav_src/models/vilmodel.py (not a VLN-DUET checkout)")
    sys.path.insert(0, src)
    sys.path.insert(0, os.path.join(HERE, "duet_support"))
    from models import vilmodel
    import transformers
    assert transformers.__file__.startswith(os.path.join(HERE, "duet_support")), transformers.__file__
    return vilmodel


def configs(repo, which):
    out = {}
    if which in ("small", "both"):
        out["small"] = duet_keys.finetune_config(SMALL)
    if which in ("full", "both"):
        path = os.path.join(repo, "pretrain_src", "config", "reverie_obj_model_config.json")
        out["full"] = duet_keys.load_config(path)
    return out


def randomize(model, seed):
    """Seeded weights in every parameter (DUET's init leaves biases 0 and LayerNorms 1)."""
    torch.manual_seed(seed)
    with torch.no_grad():
        for name, module in model.named_modules():
            if isinstance(module, torch.nn.LayerNorm):
                module.weight.normal_(1.0, 0.1)
                module.bias.normal_(0.0, 0.1)
            elif isinstance(module, torch.nn.Linear):
                # Spatial relations large enough to matter, the heads' logits of order 1.
                std = 1.0 if name.endswith("sprel_linear") else 0.02
                if name.endswith("net.3"):
                    std = module.in_features ** -0.5
                module.weight.normal_(0.0, std)
                module.bias.normal_(0.0, 0.02)
            elif isinstance(module, torch.nn.Embedding):
                module.weight.normal_(0.0, 0.05)
            elif isinstance(module, torch.nn.MultiheadAttention):
                module.in_proj_weight.normal_(0.0, 0.02)
                module.in_proj_bias.normal_(0.0, 0.02)


def duet_model(vilmodel, config, seed):
    import transformers
    model = vilmodel.GlocalTextPathNavCMT(transformers.PretrainedConfig(**config))
    randomize(model, seed)
    return model.eval()


def check_keys(model, config):
    ours = duet_keys.expected_keys(config)
    theirs = {k: list(v.shape) for k, v in model.state_dict().items()}
    if ours != theirs:
        diff = sorted(set(ours.items()) ^ set((k, tuple(v)) for k, v in theirs.items()), key=str)[:5]
        sys.exit(f"duet_parity.py: scripts/duet_support/duet_keys.py disagrees with DUET's state_dict: {diff}")


def write_config(config, path):
    """The config in DUET's JSON layout (the keys mic's DuetConfig reads)."""
    with open(path, "w") as f:
        json.dump({k: v for k, v in config.items() if k in SMALL}, f, indent=1)


def write_weights(model, config, work):
    """Both of DUET's layouts through the converter; they must give the same file."""
    sd = model.state_dict()
    fine, pre = os.path.join(work, "finetuned.pt"), os.path.join(work, "pretraining.pt")
    torch.save(layouts.finetuned(sd), fine)
    torch.save(layouts.pretraining(sd, config["hidden_size"], config["vocab_size"]), pre)
    config_path = os.path.join(work, "config.json")
    write_config(config, config_path)
    converted = {}
    for name, path in (("finetuned", fine), ("pretraining", pre)):
        out = os.path.join(work, name + ".safetensors")
        with contextlib.redirect_stdout(io.StringIO()):  # the list of dropped keys
            duet_checkpoint.main([path, out, "--config", config_path])
        converted[name] = safetensors_io.read(out)
    a, b = converted["finetuned"], converted["pretraining"]
    if a.keys() != b.keys() or any(not torch.equal(a[k], b[k]) for k in a) or any(
            not torch.equal(a[k], sd[k]) for k in sd):
        sys.exit("duet_parity.py: the two layouts' conversions differ from each other or from DUET's weights")
    return config_path, os.path.join(work, "finetuned.safetensors")


def duet_forward(model, case):
    """DUET's outputs for one case (the batch dicts of duet_inputs) and mic's input tensors."""
    outs, inputs = {}, {}
    with torch.no_grad():
        txt = case["text"]
        outs["txt_embeds"] = model("language", txt)
        pano = case["panorama"]
        outs["pano_embeds"], outs["pano_masks"] = model("panorama", pano)
        nav = navigation_batch(case["nav_spec"], outs["txt_embeds"], txt["txt_masks"], outs["pano_embeds"], pano,
                               case["generator"])
        nav_out = model("navigation", nav)
    outs.update({k: v for k, v in nav_out.items() if v is not None})
    check_exercised(nav, nav_out)
    inputs.update(txt)
    inputs.update({k: v for k, v in pano.items() if v is not None})
    for k, v in nav.items():
        if k.endswith("vpids"):
            inputs[k] = vpid_tensor(v)
        elif v is not None:
            inputs[k] = v
    return outs, inputs


def check_exercised(nav, out):
    """The batch must exercise the fusion rule: nodes scored through a candidate
    view, and unvisited non-candidates through the backtracking sum."""
    through_cand = through_back = 0
    for i, vpids in enumerate(nav["gmap_vpids"]):
        cands = set(nav["vp_cand_vpids"][i][1:])
        for j, vp in enumerate(vpids[1:], 1):
            if nav["gmap_visited_masks"][i, j]:
                continue
            changed = bool(out["fused_logits"][i, j] != out["global_logits"][i, j])
            through_cand += vp in cands and changed
            through_back += vp not in cands and changed
    if not (through_cand and through_back):
        sys.exit("duet_parity.py: the random batch does not exercise the fusion rule (a bug of the script)")


def compare(ours, theirs):
    """{output: max |difference|}, inf where shapes, masks or -inf positions differ."""
    diffs = {}
    for name, ref in theirs.items():
        got = ours.get(name)
        if got is None or got.shape != ref.shape or got.dtype != ref.dtype:
            diffs[name] = float("inf")
            continue
        if ref.dtype == torch.bool:
            diffs[name] = 0.0 if torch.equal(got, ref) else float("inf")
            continue
        finite = torch.isfinite(ref)
        if not torch.equal(finite, torch.isfinite(got)) or not torch.equal(got[~finite], ref[~finite]):
            diffs[name] = float("inf")
            continue
        diffs[name] = (got[finite] - ref[finite]).abs().max().item() if finite.any() else 0.0
    for name in ours:
        if name not in theirs:
            diffs[name] = float("inf")
    return diffs


def run_mic(tool, config_path, weights, inputs, work, tag):
    in_path, out_path = os.path.join(work, f"in_{tag}.safetensors"), os.path.join(work, f"out_{tag}.safetensors")
    safetensors_io.write(in_path, inputs)
    subprocess.run([tool, "--config", config_path, "--weights", weights, "--inputs", in_path, "--out", out_path],
                   check=True)
    return safetensors_io.read(out_path)


def check_forward(model, config, seed, tool, config_path, weights, work, fixture=None):
    """Forward parity on the cases; returns the max difference (inf on a mismatch)."""
    worst = 0.0
    for tag, case in cases(config, seed).items():
        theirs, inputs = duet_forward(model, case)
        ours = run_mic(tool, config_path, weights, inputs, work, tag)
        for name, d in sorted(compare(ours, theirs).items()):
            print(f"  {tag:12s} {name:14s} max |diff| {d:.3g}")
            worst = max(worst, d)
        if fixture:
            safetensors_io.write(os.path.join(fixture, f"inputs_{tag}.safetensors"), inputs)
            safetensors_io.write(os.path.join(fixture, f"outputs_{tag}.safetensors"), theirs)
    return worst


def cases(config, seed):
    """Batches of 3-4 episodes: with objects (one episode without any) and with no object features at all."""
    g = torch.Generator().manual_seed(seed + 1)
    views = 36 if config["hidden_size"] >= 256 else 6
    txt_lens = [30, 12, 51] if views == 36 else [9, 4, 14]
    out = {}
    out["objects"] = {"text": text_batch(config, txt_lens, g),
                      "panorama": panorama_batch(config, views, [3, 0, 5], [4, 2, 3], g),
                      "nav_spec": [(3, 4), (1, 2), (4, 0)], "generator": g}
    out["no_objects"] = {"text": text_batch(config, txt_lens + [7], g),
                         "panorama": panorama_batch(config, views, None, [2, 3, 1, 2], g),
                         "nav_spec": [(2, 3), (1, 1), (3, 2), (5, 1)], "generator": g}
    return out


# Each check returns its max difference (inf on a mismatch). A loss check (DUET's
# nav / og cross-entropy of one update against mic's trainer) takes the same arguments.
CHECKS = [check_forward]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duet-repo", required=True, help="a checkout of cshizhe/VLN-DUET")
    parser.add_argument("--mic-build", default="build", help="mic's build folder (with mic-duet-forward)")
    parser.add_argument("--config", choices=["small", "full", "both"], default="both")
    parser.add_argument("--write-fixture", metavar="DIR", help="write the small config's fixture into DIR")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    tool = os.path.join(args.mic_build, "bin", "mic-duet-forward")
    if not os.access(tool, os.X_OK):
        sys.exit(f"duet_parity.py: {tool}: not built (cmake --build {args.mic_build} --target mic-duet-forward)")
    vilmodel = import_duet(args.duet_repo)
    torch.set_num_threads(max(1, torch.get_num_threads()))
    results = {}
    for name, config in configs(args.duet_repo, args.config).items():
        print(f"{name} config (hidden {config['hidden_size']}, layers {config['num_l_layers']}/"
              f"{config['num_pano_layers']}/{config['num_x_layers']}):")
        model = duet_model(vilmodel, config, args.seed)
        check_keys(model, config)
        with tempfile.TemporaryDirectory(prefix="duet_parity_") as work:
            config_path, weights = write_weights(model, config, work)
            fixture = args.write_fixture if name == "small" else None
            if fixture:
                os.makedirs(fixture, exist_ok=True)
                safetensors_io.write(os.path.join(fixture, "weights.safetensors"), safetensors_io.read(weights))
                with open(config_path) as src, open(os.path.join(fixture, "config.json"), "w") as dst:
                    dst.write(src.read())
            results[name] = max(check(model, config, args.seed, tool, config_path, weights, work, fixture)
                                for check in CHECKS)
        del model
    ok = all(d <= TOLERANCE for d in results.values())
    print("PASS" if ok else "FAIL", "(tolerance %g):" % TOLERANCE,
          ", ".join(f"{k} {v:.3g}" for k, v in results.items()))
    print(f"max difference: {max(results.values()):.3g}")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
