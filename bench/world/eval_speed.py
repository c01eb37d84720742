#!/usr/bin/env python3
"""`mic eval` against the official REVERIE evaluator, side by side in one run.

The official script is tasks/REVERIE/eval_release.py of the REVERIE repository
(github.com/YuankaiQi/REVERIE); it is not in mic, pass your copy with
--eval-release. It imports `load_datasets` and `load_nav_graphs` from the
repository's utils module, which this bench writes beside it (the standard
Matterport3D loaders: the split's JSON, and networkx graphs weighted by the
Euclidean distance of the pose translations), and reads data/BBox beside
itself, which becomes a link to the data's BBox folder. It needs networkx and
numpy (Debian: python3-networkx python3-numpy).

Both sides score the same submission file per split, as processes a user
starts (interpreter / binary start-up included), alternating, and must agree
on every metric. mic runs warm (its world cache filled), cold (a fresh cache
folder each time: parse and write it) and with MIC_WORLD_CACHE=off.

  python3 bench/world/eval_speed.py --eval-release /path/to/eval_release.py \
      --mic build/bin/mic [--data ../shared/data] [--repeats 5]

Splits: val_seen (1,384 instructions) and train-3433, the first 1,566 paths
of REVERIE train (3,433 instructions), written to the work folder.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

UTILS = '''
import json, os
import networkx as nx
DATA = os.environ["EVAL_SPEED_DATA"]
EPISODES = os.environ["EVAL_SPEED_EPISODES"]

def load_datasets(splits):
    data = []
    for split in splits:
        with open(EPISODES.replace("{split}", split)) as f:
            data += json.load(f)
    return data

def load_nav_graphs(scans):
    def distance(a, b):
        return sum((a["pose"][k] - b["pose"][k]) ** 2 for k in (3, 7, 11)) ** 0.5
    graphs = {}
    for scan in scans:
        with open(os.path.join(DATA, "connectivity", "%s_connectivity.json" % scan)) as f:
            data = json.load(f)
        G = nx.Graph()
        for i, item in enumerate(data):
            if not item["included"]:
                continue
            for j, conn in enumerate(item["unobstructed"]):
                if conn and data[j]["included"]:
                    assert data[j]["unobstructed"][i], "Graph should be undirected"
                    G.add_edge(item["image_id"], data[j]["image_id"], weight=distance(item, data[j]))
        graphs[scan] = G
    return graphs
'''

RUN_OFFICIAL = '''
import json, sys
sys.path.insert(0, sys.argv[1])
import eval_release
ev = eval_release.Evaluation(sys.argv[2], "instructions")
print(json.dumps({k: float(v) for k, v in ev.score(sys.argv[3], "whole").items()}))
'''


def shortest_path_submission(data, episodes):
    """A submission with some misses: every third instruction stops one hop short and grounds nothing."""
    import networkx as nx
    graphs, out = {}, []
    for ep in episodes:
        scan = ep["scan"]
        if scan not in graphs:
            with open(os.path.join(data, "connectivity", scan + "_connectivity.json")) as f:
                conn = json.load(f)
            g = nx.Graph()
            for i, item in enumerate(conn):
                for j, u in enumerate(item["unobstructed"]):
                    if item["included"] and u and conn[j]["included"]:
                        g.add_edge(item["image_id"], conn[j]["image_id"],
                                   weight=sum((item["pose"][k] - conn[j]["pose"][k]) ** 2 for k in (3, 7, 11)) ** 0.5)
            graphs[scan] = g
        path = nx.dijkstra_path(graphs[scan], ep["path"][0], ep["path"][-1])
        for k in range(len(ep["instructions"])):
            miss = (len(out) % 3 == 0) and len(path) > 1
            traj = path[:-1] if miss else path
            out.append({"instr_id": "%s_%d" % (ep["id"], k), "trajectory": [[v, 0.0, 0.0] for v in traj],
                        "predObjId": None if miss else int(ep["objId"])})
    return out


def timed(cmd, env=None):
    t = time.perf_counter()
    res = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if res.returncode != 0:
        sys.exit("failed: %s\n%s" % (" ".join(cmd), res.stderr))
    return wall, json.loads(res.stdout.strip().splitlines()[-1])


def same_metrics(official, mic):
    pairs = {"length": "TL", "success_rate": "SR", "oracle success_rate": "OSR", "spl": "SPL", "rgs": "RGS", "rgspl": "RGSPL"}
    for o, m in pairs.items():
        want = official[o] if m == "TL" else 100 * official[o]  # mic --json: TL in metres, the rest in percent
        if abs(want - mic[m]) > 1e-9 * max(1.0, abs(want)):
            sys.exit("metrics differ: official %s=%r, mic %s=%r" % (o, official[o], m, mic[m]))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--eval-release", required=True, help="the official tasks/REVERIE/eval_release.py")
    ap.add_argument("--mic", required=True, help="the mic binary")
    ap.add_argument("--data", default=os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data"))
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    data = os.path.abspath(args.data)
    work = tempfile.mkdtemp(prefix="mic_eval_speed_")
    try:
        official_dir = os.path.join(work, "official")
        os.makedirs(os.path.join(official_dir, "data"))
        shutil.copy(args.eval_release, os.path.join(official_dir, "eval_release.py"))
        with open(os.path.join(official_dir, "utilsFast.py"), "w") as f:
            f.write(UTILS)
        os.symlink(os.path.join(data, "reverie", "BBox"), os.path.join(official_dir, "data", "BBox"))
        episodes = os.path.join(work, "REVERIE_{split}.json")
        os.symlink(os.path.join(data, "reverie", "REVERIE_val_seen.json"), episodes.replace("{split}", "val_seen"))
        with open(os.path.join(data, "reverie", "REVERIE_train.json")) as f:
            train = json.load(f)
        with open(episodes.replace("{split}", "train-3433"), "w") as f:
            json.dump(train[:1566], f)
        config = os.path.join(work, "data.yaml")
        with open(config, "w") as f:
            f.write("data:\n  root: %s\n  episodes: %s\n" % (data, episodes))
        env = dict(os.environ, EVAL_SPEED_DATA=data, EVAL_SPEED_EPISODES=episodes)
        cache = os.path.join(work, "cache")
        rows = []
        for split in ("val_seen", "train-3433"):
            with open(episodes.replace("{split}", split)) as f:
                eps = json.load(f)
            sub = os.path.join(work, split + "_submission.json")
            with open(sub, "w") as f:
                json.dump(shortest_path_submission(data, eps), f)
            official_cmd = [sys.executable, "-c", RUN_OFFICIAL, official_dir, split, sub]
            mic_cmd = [args.mic, "eval", "--config", config, "--split", split, "--submission", sub, "--json"]
            times = {"official": [], "warm": [], "cold": [], "nocache": []}
            timed(mic_cmd, dict(env, MIC_CACHE_DIR=cache))  # fill the cache once
            for r in range(args.repeats):
                t, official = timed(official_cmd, env)
                times["official"].append(t)
                t, mic = timed(mic_cmd, dict(env, MIC_CACHE_DIR=cache))
                times["warm"].append(t)
                same_metrics(official, mic)
                cold = os.path.join(work, "cold%d" % r)
                times["cold"].append(timed(mic_cmd, dict(env, MIC_CACHE_DIR=cold))[0])
                shutil.rmtree(cold)
                times["nocache"].append(timed(mic_cmd, dict(env, MIC_WORLD_CACHE="off"))[0])
            n = sum(len(e["instructions"]) for e in eps)
            rows.append((split, n, {k: statistics.median(v) for k, v in times.items()}))
        print("| split | instructions | official s | mic warm s | mic cold s | mic no cache s | official / warm | official / cold | official / no cache |")
        print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
        for split, n, m in rows:
            print("| %s | %d | %.3f | %.4f | %.3f | %.3f | %.1fx | %.1fx | %.1fx |" % (
                split, n, m["official"], m["warm"], m["cold"], m["nocache"], m["official"] / m["warm"],
                m["official"] / m["cold"], m["official"] / m["nocache"]))
        print("medians of %d alternating runs; every run's metrics equal the official script's" % args.repeats)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
