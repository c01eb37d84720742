"""scripts/duet_checkpoint.py on files written by torch.save in DUET's two
layouts (fine-tuned: {'vln_bert': {'state_dict': ...}, 'critic': ...};
pretraining: a state_dict with 'module.' prefixes and the heads outside
'bert.'), full-size config, random weights: converted, then loaded and run by
mic-duet-forward; and bad files refused naming the key."""
import json
import os
import subprocess
import sys

import pytest
import torch

from mic_testing import SOURCE

sys.path.insert(0, os.path.join(SOURCE, "scripts"))
from duet_support import duet_keys, layouts, safetensors_io  # noqa: E402
from duet_support.duet_inputs import navigation_batch, panorama_batch, text_batch, vpid_tensor  # noqa: E402

TOOL = os.environ["MIC_DUET_FORWARD"]
CONVERTER = os.path.join(SOURCE, "scripts", "duet_checkpoint.py")
FULL = duet_keys.REVERIE_FINETUNE
SMALL_JSON = os.path.join(SOURCE, "tests", "plugins", "policy", "duet", "fixtures", "config.json")


def random_weights(config, seed):
    g = torch.Generator().manual_seed(seed)
    return {k: torch.randn(shape, generator=g) * 0.02 for k, shape in duet_keys.expected_keys(config).items()}


def convert(tmp_path, states, name, config_path=None):
    src, out = tmp_path / f"{name}.pt", tmp_path / f"{name}.safetensors"
    torch.save(states, src)
    args = [sys.executable, CONVERTER, str(src), str(out)] + (["--config", config_path] if config_path else [])
    return subprocess.run(args, capture_output=True, text=True), out


def forward_inputs(config):
    g = torch.Generator().manual_seed(5)
    inputs = text_batch(config, [6, 3], g)
    pano = panorama_batch(config, 36, [2, 0], [3, 2], g)
    inputs.update({k: v for k, v in pano.items() if v is not None})
    pano_embeds = torch.randn(2, 38, config["hidden_size"], generator=g)
    txt_embeds = torch.randn(2, 6, config["hidden_size"], generator=g)
    nav = navigation_batch([(2, 1), (1, 0)], txt_embeds, inputs["txt_masks"], pano_embeds, pano, g)
    inputs.update({k: vpid_tensor(v) if k.endswith("vpids") else v for k, v in nav.items()})
    return inputs


def run_forward(tmp_path, config_path, weights, inputs):
    in_path, out_path = tmp_path / "in.safetensors", tmp_path / "out.safetensors"
    safetensors_io.write(in_path, inputs)
    p = subprocess.run([TOOL, "--config", config_path, "--weights", str(weights), "--inputs", str(in_path),
                        "--out", str(out_path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return safetensors_io.read(out_path)


def test_full_size_checkpoints_in_both_layouts_convert_and_run(tmp_path):
    config = duet_keys.load_config(None)
    weights = random_weights(config, 0)
    p_fine, fine = convert(tmp_path, layouts.finetuned(weights, data_parallel=True), "finetuned")
    assert p_fine.returncode == 0, p_fine.stderr
    p_pre, pre = convert(tmp_path, layouts.pretraining(weights, 768, 30522), "pretraining")
    assert p_pre.returncode == 0, p_pre.stderr
    assert "lang_self_att" in p_pre.stdout and "mlm_head" in p_pre.stdout  # what DUET drops, listed
    converted = safetensors_io.read(fine)
    assert list(converted) == list(weights)
    assert all(torch.equal(converted[k], weights[k]) for k in weights)
    del converted
    config_path = tmp_path / "model_config.json"
    config_path.write_text(json.dumps(FULL))
    inputs = forward_inputs(config)
    out_fine = run_forward(tmp_path, str(config_path), fine, inputs)
    out_pre = run_forward(tmp_path, str(config_path), pre, inputs)
    assert set(out_fine) == {"txt_embeds", "pano_embeds", "pano_masks", "gmap_embeds", "vp_embeds",
                             "global_logits", "local_logits", "fused_logits", "obj_logits"}
    assert out_fine["txt_embeds"].shape == (2, 6, 768) and out_fine["pano_embeds"].shape == (2, 38, 768)
    for k in out_fine:
        assert torch.equal(out_fine[k], out_pre[k]), k
    assert torch.isfinite(out_fine["fused_logits"][:, 0]).all()


@pytest.fixture
def small():
    with open(SMALL_JSON) as f:
        return duet_keys.finetune_config(json.load(f))


def test_mis_keyed_file_is_refused_naming_the_key(tmp_path, small):
    weights = random_weights(small, 1)
    weights["global_encoder.sprel.weight"] = weights.pop("global_encoder.sprel_linear.weight")
    p, _ = convert(tmp_path, layouts.finetuned(weights), "fine_mis_keyed", SMALL_JSON)
    assert p.returncode != 0 and "global_encoder.sprel.weight: unexpected key" in p.stderr, p.stderr
    p, _ = convert(tmp_path, layouts.pretraining(weights, 32, 60), "pre_mis_keyed", SMALL_JSON)
    assert p.returncode != 0 and "global_encoder.sprel_linear.weight: missing" in p.stderr, p.stderr


def test_mis_shaped_file_is_refused_naming_the_key(tmp_path, small):
    weights = random_weights(small, 2)
    weights["og_head.net.0.weight"] = torch.zeros(32, 31)
    p, _ = convert(tmp_path, layouts.finetuned(weights), "mis_shaped", SMALL_JSON)
    assert p.returncode != 0, p.stdout
    assert "og_head.net.0.weight: shape [32, 31] in the file, the model expects [32, 32]" in p.stderr, p.stderr


def test_converted_small_checkpoint_runs_like_the_fixture(tmp_path, small):
    """The fixture's weights, saved by torch.save in DUET's fine-tuned layout, convert back to themselves."""
    fixture = os.path.dirname(SMALL_JSON)
    weights = safetensors_io.read(os.path.join(fixture, "weights.safetensors"))
    p, out = convert(tmp_path, layouts.finetuned(weights), "fixture", SMALL_JSON)
    assert p.returncode == 0, p.stderr
    inputs = safetensors_io.read(os.path.join(fixture, "inputs_objects.safetensors"))
    expected = safetensors_io.read(os.path.join(fixture, "outputs_objects.safetensors"))
    got = run_forward(tmp_path, SMALL_JSON, out, inputs)
    for k, ref in expected.items():
        finite = torch.isfinite(ref) if ref.dtype != torch.bool else torch.ones_like(ref)
        assert torch.equal(torch.isfinite(got[k]), finite) if ref.dtype != torch.bool else torch.equal(got[k], ref)
        if ref.dtype != torch.bool:
            assert (got[k][finite] - ref[finite]).abs().max() <= 1e-5, k
