#!/usr/bin/env python3
"""Cell throughput with a language model: one GOSP + dynamic SODP cell
(hli, gosp, sodp mode dynamic; roasp-clip-labels, tfidf, explorer) over the
first --episodes val_seen episodes, `mic run --jobs J`, each prompt sent on its
own (--lm-batch 1) against coalesced across episodes (--lm-batch B), in the
same run, with a fresh LM cache each time (every prompt reaches the model):

- gpt2: GPT-2 124M shapes with random weights (as bench/gpt2 makes them),
  on the CPU; one at a time with gpt2 `threads: 1` (the J workers' calls run
  side by side), coalesced with `threads: J` (one batched call uses the J cores);
- openai: bench/lm_cell/latency_server.py, an OpenAI-compatible server that
  costs --latency-ms per request (what a remote model costs); coalesced
  with the plugin's `parallel: B`.

Both modes must write byte-identical submission.json files. Prints, per
backend and mode: wall s, episodes/s, prompts/s, model calls, and the share
of time in the model: for one at a time the episodes' summed wait on the
model / (wall x J workers); coalesced, the dispatcher's time inside the
plugin / wall.

  python3 bench/lm_cell/cell_throughput.py --mic build/bin/mic \
      --writer build/bin/bench_write_gpt2_124m [--episodes 200] [--jobs 2] [--batch 8] \
      [--latency-ms 200] [--backends gpt2,openai]
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))

EXPERIMENT = """name: cell_throughput_{tag}
split: val_seen
max_actions: 15
episodes: {episodes}
defaults:
  perceiver: roasp-clip-labels
  demo_selector: tfidf
  policy: explorer
  lm: {lm}
  seed: 0
include:
  - {{name: gosp_sodp, planner: [hli, gosp, {{name: sodp, params: {{mode: dynamic}}}}]}}
"""


def run_cell(args, work, tag, lm, batch):
    exp = os.path.join(work, tag + ".yaml")
    with open(exp, "w") as f:
        f.write(EXPERIMENT.format(tag=tag, episodes=args.episodes, lm=lm))
    out = os.path.join(work, "out-" + tag)
    cmd = [args.mic, "run", exp, "--jobs", str(args.jobs), "--lm-batch", str(batch), "--out", out,
           "--lm-cache", os.path.join(work, tag + ".sqlite"), "--cache-dir", os.path.join(work, "cache")]
    t = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if res.returncode != 0:
        sys.exit("failed (%d): %s\n%s" % (res.returncode, " ".join(cmd), res.stderr[-3000:]))
    log = res.stderr + res.stdout
    m = re.search(r"LM: (\d+) prompt\(s\) sent to models \(episodes waited ([0-9.e+-]+) s", log)
    if not m:
        sys.exit("no LM line in the log of %s:\n%s" % (tag, log[-2000:]))
    row = {"wall": wall, "prompts": int(m.group(1)), "waited": float(m.group(2)), "calls": int(m.group(1))}
    b = re.search(r"LM batching: (\d+) prompt\(s\) in (\d+) model call\(s\), largest (\d+), ([0-9.e+-]+) s", log)
    if b:
        row.update(calls=int(b.group(2)), largest=int(b.group(3)), model=float(b.group(4)))
    subs = []
    for root, _, files in os.walk(out):
        subs += [os.path.join(root, f) for f in files if f == "submission.json"]
    if len(subs) != 1:
        sys.exit("expected one submission.json under %s, found %d" % (out, len(subs)))
    with open(subs[0], "rb") as f:
        row["submission"] = f.read()
    return row


def report(backend, rows, args):
    for mode, r in rows:
        eps = args.episodes / r["wall"]
        share = (r["model"] / r["wall"]) if "model" in r else r["waited"] / (r["wall"] * args.jobs)
        print("| %s | %s | %.1f | %.2f | %.2f | %d | %d | %s | %.0f%% |" % (
            backend, mode, r["wall"], eps, r["prompts"] / r["wall"], r["prompts"], r["calls"],
            r.get("largest", 1), 100 * share))
    speed = rows[0][1]["wall"] / rows[1][1]["wall"]
    same = rows[0][1]["submission"] == rows[1][1]["submission"]
    print("| %s | coalesced / one at a time | %.2fx | | | | | | submissions identical: %s |" % (backend, speed, same))
    if not same:
        sys.exit("the coalesced run's submission differs from the one-at-a-time run's")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mic", required=True)
    ap.add_argument("--writer", help="bench_write_gpt2_124m (needed for gpt2 when --model-dir holds no weights)")
    ap.add_argument("--model-dir", default="/tmp/mic_gpt2_bench_124m")
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--latency-ms", type=float, default=200.0)
    ap.add_argument("--backends", default="gpt2,openai")
    args = ap.parse_args()
    work = tempfile.mkdtemp(prefix="mic_cell_throughput_")
    server = None
    print("| backend | mode | wall s | episodes/s | prompts/s | prompts | model calls | largest call | time in the model |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    try:
        for backend in args.backends.split(","):
            if backend == "gpt2":
                if not os.path.exists(os.path.join(args.model_dir, "model.safetensors")):
                    subprocess.run([args.writer, args.model_dir], check=True)
                lm = lambda threads: "{name: gpt2, params: {model_dir: %s, threads: %d, max_batch: %d}}" % (
                    args.model_dir, threads, args.batch)
                rows = [("one at a time", run_cell(args, work, "gpt2-1", lm(1), 1)),
                        ("coalesced", run_cell(args, work, "gpt2-b", lm(args.jobs), args.batch))]
            elif backend == "openai":
                server = subprocess.Popen([sys.executable, os.path.join(HERE, "latency_server.py"), "--latency-ms",
                                           str(args.latency_ms)], stdout=subprocess.PIPE, text=True)
                port = int(server.stdout.readline().split()[1])
                lm = lambda parallel: "{name: openai, params: {base_url: 'http://127.0.0.1:%d/v1', parallel: %d}}" % (
                    port, parallel)
                rows = [("one at a time", run_cell(args, work, "openai-1", lm(1), 1)),
                        ("coalesced", run_cell(args, work, "openai-b", lm(args.batch), args.batch))]
            else:
                sys.exit("unknown backend " + backend)
            report(backend, rows, args)
            sys.stdout.flush()
    finally:
        if server:
            server.terminate()
            server.wait()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
