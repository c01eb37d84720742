#!/usr/bin/python3
"""mic's DUET port against DUET's eager PyTorch code, per episode, on this CPU.

  /usr/bin/python3 bench/duet/bench_duet.py --duet-repo PATH [--mic-build build] [--threads 2]
                                            [--batches 1,4,8] [--steps 8] [--repeat 3]

Full-size config (the checkout's reverie_obj_model_config.json with
get_vlnbert_models()'s overrides), seeded random weights, batches of
episodes: an episode is the text once (instructions of 40-100 tokens, as
MiC's W_I + W_G + W_S), then --steps steps of panorama (36 views, up to 20
objects) and navigation (a graph of 6 visited and up to 12 unvisited nodes)
on one representative step. DUET's side runs in this process under
torch.no_grad() with torch.set_num_threads(--threads); mic's is
mic-duet-forward --episode-steps with --threads, eval, inference mode. Both
times exclude loading; the two alternate, the best of --repeat episodes each.
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPTS = os.path.join(HERE, "..", "..", "scripts")
sys.path.insert(0, SCRIPTS)
import torch  # noqa: E402

import duet_parity  # noqa: E402
from duet_support import safetensors_io  # noqa: E402
from duet_support.duet_inputs import navigation_batch, panorama_batch, text_batch, vpid_tensor  # noqa: E402


def episode_batch(config, B, g):
    txt_lens = torch.randint(40, 101, (B,), generator=g).tolist()
    obj_lens = torch.randint(0, 21, (B,), generator=g).tolist()
    n_cands = torch.randint(2, 7, (B,), generator=g).tolist()
    spec = [(6, int(torch.randint(0, 7, (1,), generator=g))) for _ in range(B)]
    return text_batch(config, txt_lens, g), panorama_batch(config, 36, obj_lens, n_cands, g), spec


def duet_episode_ms(model, text, pano, nav, steps):
    with torch.no_grad():
        start = time.perf_counter()
        nav["txt_embeds"] = model("language", text)
        for _ in range(steps):
            model("panorama", pano)
            model("navigation", nav)
        return (time.perf_counter() - start) * 1000


def mic_episode_ms(tool, config_path, weights, in_path, steps, threads, work):
    """One timed episode after a warm-up one (mic-duet-forward --episode-steps)."""
    p = subprocess.run([tool, "--config", config_path, "--weights", weights, "--inputs", in_path,
                        "--out", os.path.join(work, "out.safetensors"), "--threads", str(threads), "--repeat", "1",
                        "--episode-steps", str(steps)], capture_output=True, text=True, check=True)
    return float(re.search(r"mean_ms ([0-9.e+-]+)", p.stdout).group(1))


def best_of_interleaved(model, text, pano, nav, args, tool, config_path, weights, in_path, work):
    """DUET and mic alternate, so that the load of a shared machine falls on both alike."""
    duet_episode_ms(model, text, pano, nav, args.steps)  # warm-up
    duet, mic = [], []
    for _ in range(args.repeat):
        duet.append(duet_episode_ms(model, text, pano, nav, args.steps))
        mic.append(mic_episode_ms(tool, config_path, weights, in_path, args.steps, args.threads, work))
    return min(duet), min(mic)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duet-repo", required=True)
    parser.add_argument("--mic-build", default="build")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--batches", default="1,4,8")
    parser.add_argument("--steps", type=int, default=8)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    tool = os.path.join(args.mic_build, "bin", "mic-duet-forward")
    torch.set_num_threads(args.threads)
    vilmodel = duet_parity.import_duet(args.duet_repo)
    config = duet_parity.configs(args.duet_repo, "full")["full"]
    model = duet_parity.duet_model(vilmodel, config, seed=0)
    g = torch.Generator().manual_seed(3)
    print(f"threads {args.threads}, steps per episode {args.steps}, best of {args.repeat}; load {os.getloadavg()[0]:.1f}")
    print("| episodes per batch | DUET eager (ms / episode) | mic (ms / episode) | DUET / mic |")
    print("| --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory(prefix="bench_duet_") as work:
        config_path = os.path.join(work, "config.json")
        weights = os.path.join(work, "weights.safetensors")
        duet_parity.write_config(config, config_path)
        safetensors_io.write(weights, model.state_dict())
        for B in [int(b) for b in args.batches.split(",")]:
            text, pano, spec = episode_batch(config, B, g)
            with torch.no_grad():
                txt_embeds = model("language", text)
                pano_embeds, _ = model("panorama", pano)
            nav = navigation_batch(spec, txt_embeds, text["txt_masks"], pano_embeds, pano, g)
            inputs = dict(text)
            inputs.update({k: v for k, v in pano.items() if v is not None})
            inputs.update({k: vpid_tensor(v) if k.endswith("vpids") else v for k, v in nav.items() if v is not None})
            in_path = os.path.join(work, "in.safetensors")
            safetensors_io.write(in_path, inputs)
            duet_ms, mic_ms = best_of_interleaved(model, text, pano, nav, args, tool, config_path, weights, in_path, work)
            duet_ms, mic_ms = duet_ms / B, mic_ms / B
            print(f"| {B} | {duet_ms:.1f} | {mic_ms:.1f} | {duet_ms / mic_ms:.2f}x |", flush=True)
    print(f"load after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
