#!/usr/bin/python3
"""Whole-episode parity of mic's duet policy with DUET's own agent.

  PYTHONPATH=build/python /usr/bin/python3 scripts/duet_episode_parity.py --duet-repo PATH
      [--mic-build build] [--data ../shared/data] [--scans 4] [--per-scan 5] [--batch 4] [--seed 0]
      [--max-objects 3] [--work DIR] [--report FILE.json]

Runs DUET's ReverieObjectNavBatch and GMapObjectNavAgent.rollout (eval,
argmax feedback) from the user's VLN-DUET checkout, with `import MatterSim`
resolved to mic's module (build/python, core/world/mattersim.hpp), on the
first val_seen episodes of a few scans, and mic's duet policy (`mic.Agent`
over an experiment file: planner hli, so W = W_I) on the same episodes, both
with:
  * random view and object features written in DUET's HDF5 layout (h5py,
    python3-h5py) for every viewpoint of those scans (views wider than
    image_feat_size, up to max_objects + 2 objects with REVERIE's ids);
  * the same random weights of a small GlocalTextPathNavCMT (DUET's model,
    built and converted as scripts/duet_parity.py does);
  * the same token ids (bert-base-uncased WordPiece, duet_episode_support/wordpiece.py
    writes DUET's `instr_encoding`s, the plugin tokenizes W itself).
Exit 0 only when every episode's action targets (each move, then the stop
node), predicted object and walked trajectory are identical: the duet policy
declares mic::kMovesOnSeenGraph, so mic's environment walks each global move
along the graph the agent has seen, as DUET walks its own map (FloydGraph
over the edges it observed). The report also gives how many actions walk
more than one hop and the trajectory lengths of both.

DUET's code runs unmodified; its imports of line_profiler and jsonlines get
the stand-ins of scripts/duet_episode_support, `transformers` gets
scripts/duet_support's; `.cuda()` is the identity (CPU) and numpy's removed
np.bool alias is restored, in this process only.
"""
import argparse
import collections
import glob
import json
import math
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "duet_episode_support"))
try:
    import numpy as np
    import torch
    import h5py
except ImportError as e:
    sys.exit(f"duet_episode_parity.py: {e}: run it with Debian's /usr/bin/python3 "
             "(apt-get install python3-torch python3-h5py python3-networkx)")
import duet_parity  # noqa: E402  (the model helper's: DUET's model, random weights, the converter)
from wordpiece import WordPiece  # noqa: E402

SMALL = dict(duet_parity.SMALL, vocab_size=30522, max_position_embeddings=512)


def cpu_only():
    torch.Tensor.cuda = lambda self, *a, **k: self
    torch.nn.Module.cuda = lambda self, *a, **k: self
    if "bool" not in np.__dict__:
        np.bool = bool


def spread_navigation_logits(model, global_scale, local_scale):
    """With random weights the local stop logit beats every move at every step (episodes of no moves): scale the
    action heads' last layers (the global one negated) so that stops, moves and global moves all occur."""
    with torch.no_grad():
        model.global_sap_head.net[-1].weight.mul_(global_scale)
        model.local_sap_head.net[-1].weight.mul_(local_scale)


def pick_episodes(data, scans, per_scan):
    with open(os.path.join(data, "reverie", "REVERIE_val_seen.json")) as f:
        items = json.load(f)
    by_scan = collections.OrderedDict()
    for item in sorted(items, key=lambda x: (x["scan"], x["id"])):
        by_scan.setdefault(item["scan"], []).append(item)
    chosen = []
    for scan in list(by_scan)[:scans]:
        n = 0
        for item in by_scan[scan]:
            for j, instr in enumerate(item["instructions"]):
                if n < per_scan:
                    chosen.append((item, j, instr))
                    n += 1
    return chosen


def scan_viewpoints(data, scan):
    with open(os.path.join(data, "connectivity", f"{scan}_connectivity.json")) as f:
        return [r["image_id"] for r in json.load(f) if r["included"]]


def object_ids(data, scan, vp):
    path = os.path.join(data, "reverie", "BBox", f"{scan}_{vp}.json")
    if not os.path.exists(path):
        return [], {}
    with open(path) as f:
        objs = json.load(f).get(vp, {})
    return [int(k) for k in objs], objs


def write_features(data, scans, work, image_feat_size, obj_feat_size, max_objects, seed):
    """DUET's layout: a (36, D) float32 dataset per {scan}_{vp}; objects (n, D) with attributes."""
    rng = np.random.default_rng(seed)
    views, objects = os.path.join(work, "views.hdf5"), os.path.join(work, "objects.hdf5")
    obj2vps = {}
    with h5py.File(views, "w") as fv, h5py.File(objects, "w") as fo:
        for scan in scans:
            for vp in scan_viewpoints(data, scan):
                key = f"{scan}_{vp}"
                fv.create_dataset(key, data=rng.standard_normal((36, image_feat_size + 3)).astype(np.float32))
                ids, annotated = object_ids(data, scan, vp)
                for obj_id, info in annotated.items():
                    if info.get("visible_pos"):
                        obj2vps.setdefault(f"{scan}_{obj_id}", []).append(vp)
                n = int(rng.integers(0, max_objects + 3))
                if n == 0:
                    continue  # no dataset: DUET's ObjectFeatureDB gives no objects
                ids = (ids + [900000 + k for k in range(n)])[:n]
                ds = fo.create_dataset(key, data=rng.standard_normal((n, obj_feat_size)).astype(np.float32))
                ds.attrs["obj_ids"] = np.array(ids, dtype=np.int64)
                ds.attrs["bboxes"] = rng.uniform(0, 400, (n, 4)).astype(np.float32)
                ds.attrs["directions"] = np.stack([rng.uniform(0, 2 * math.pi, n),
                                                   rng.uniform(-0.6, 0.6, n)], 1).astype(np.float32)
                ds.attrs["sizes"] = rng.uniform(10, 400, (n, 2)).astype(np.float32)
    return views, objects, obj2vps


def duet_run(repo, data, episodes, views, objects, obj2vps, model, args):
    sys.path.insert(0, os.path.join(repo, "map_nav_src"))
    from reverie.agent_obj import GMapObjectNavAgent
    from reverie.agent_base import BaseAgent
    from reverie.data_utils import ObjectFeatureDB
    from reverie.env import ReverieObjectNavBatch
    from utils.data import ImageFeaturesDB
    from models.model import VLNBert

    vocab = WordPiece(os.path.join(data, "tokenizers", "bert-base-uncased", "vocab.txt"))
    instr_data = []
    for item, j, instr in episodes:
        instr_data.append({"scan": item["scan"], "path": item["path"], "heading": item["heading"],
                           "path_id": item["id"].split("_")[0], "objId": item["objId"],
                           "instr_id": f"{item['id']}_{j}", "instruction": instr,
                           "instr_encoding": vocab.encode(instr)[:args.max_instr_len]})
    env = ReverieObjectNavBatch(ImageFeaturesDB(views, args.image_feat_size), ObjectFeatureDB(objects, args.obj_feat_size),
                                instr_data, os.path.join(data, "connectivity"), obj2vps, batch_size=args.batch,
                                angle_feat_size=4, max_objects=args.max_objects, seed=args.seed, name="val_seen")
    vln = VLNBert.__new__(VLNBert)  # VLNBert without get_vlnbert_models (no checkpoint file, no Hugging Face)
    torch.nn.Module.__init__(vln)
    vln.args, vln.vln_bert, vln.drop_env = args, model, torch.nn.Dropout(p=args.feat_dropout)
    agent = GMapObjectNavAgent.__new__(GMapObjectNavAgent)  # Seq2SeqAgent's __init__ wants GPUs and optimizers
    BaseAgent.__init__(agent, env)
    agent.args, agent.vln_bert, agent.critic = args, vln, torch.nn.Identity()
    agent.scanvp_cands, agent.logs = {}, collections.defaultdict(list)
    with torch.no_grad():
        agent.test(use_dropout=False, feedback="argmax")
    return {r["instr_id"]: r for r in agent.get_results()}


def mic_run(build, data, episodes, config_path, weights, views, objects, args, work):
    import mic
    ids = [f"{item['id']}_{j}" for item, j, _ in episodes]
    params = {"model_config": config_path, "checkpoint": weights, "view_features": views, "object_features": objects,
              "image_feat_size": args.image_feat_size, "obj_feat_size": args.obj_feat_size,
              "max_objects": args.max_objects, "max_instr_len": args.max_instr_len, "device": "cpu"}
    experiment = {"name": "duet_episode_parity", "split": "val_seen", "episodes": ids, "max_actions": 15,
                  "plugin_path": [os.path.join(os.path.abspath(build), "plugins")],
                  "defaults": {"planner": ["hli"], "perceiver": "none", "policy": {"name": "duet", "params": params},
                               "seed": 0}}
    path = os.path.join(work, "experiment.yaml")
    with open(path, "w") as f:
        json.dump(experiment, f)  # JSON is YAML
    agent = mic.Agent(path, data=data)
    return {i: agent.run_episode(i) for i in ids}, agent.world


def split_walk(trajectory, targets):
    """mic's walked viewpoints cut after each action's target (shortest paths never pass their target early)."""
    vps = [p[0] for p in trajectory]
    out, k = [], 1
    for t in targets:
        seg = []
        while k < len(vps):
            seg.append(vps[k])
            k += 1
            if seg[-1] == t:
                break
        out.append(seg)
    return out


def compare(duet, ours, world_distance):
    bad, stats = [], collections.Counter()
    for instr_id, r in ours.items():
        d = duet[instr_id]
        if r["error"]:
            bad.append(f"{instr_id}: mic: {r['error']}")
            continue
        moves = [s["action"]["move"] for s in r["steps"] if "move" in s["action"]]
        stop = r["steps"][-1]["action"]
        here = moves[-1] if moves else r["trajectory"][0][0]
        targets = moves + ([stop["at"]] if stop.get("at") and stop["at"] != here else [])
        duet_paths = d["trajectory"][1:]
        duet_targets = [p[-1] for p in duet_paths]
        pred = stop.get("stop", -1)
        duet_pred = -1 if d["pred_objid"] is None else int(d["pred_objid"])
        if targets != duet_targets or pred != duet_pred:
            bad.append(f"{instr_id}: mic {targets} obj {pred}; DUET {duet_targets} obj {duet_pred}")
            continue
        walks = split_walk(r["trajectory"], targets)
        differ = [a != b for a, b in zip(duet_paths, walks)]
        if any(differ):
            k = differ.index(True)
            bad.append(f"{instr_id}: action {k} walked {walks[k]} in mic, {duet_paths[k]} in DUET")
        stats["episodes"] += 1
        stats["actions"] += len(targets)
        stats["multi_hop_actions"] += sum(len(p) > 1 for p in duet_paths)
        stats["actions_path_differs"] += sum(differ)
        stats["episodes_path_differs"] += any(differ)
        stats["tl_mic"] += sum(world_distance(instr_id, a[0], b[0]) for a, b in zip(r["trajectory"], r["trajectory"][1:]))
        full = [d["trajectory"][0][0]] + [vp for p in duet_paths for vp in p]
        stats["tl_duet"] += sum(world_distance(instr_id, a, b) for a, b in zip(full, full[1:]))
    return bad, stats


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duet-repo", required=True)
    ap.add_argument("--mic-build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data"))
    ap.add_argument("--scans", type=int, default=4)
    ap.add_argument("--per-scan", type=int, default=5)
    ap.add_argument("--batch", type=int, default=4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-objects", type=int, default=3)
    ap.add_argument("--global-scale", type=float, default=-30.0)
    ap.add_argument("--local-scale", type=float, default=1.0)
    ap.add_argument("--work", default="")
    ap.add_argument("--report", default="")
    opts = ap.parse_args(argv)
    cpu_only()
    data = os.path.abspath(opts.data)
    work = opts.work or tempfile.mkdtemp(prefix="duet_episode_parity_")
    os.makedirs(work, exist_ok=True)
    args = argparse.Namespace(image_feat_size=SMALL["image_feat_size"], obj_feat_size=SMALL["obj_feat_size"],
                              max_objects=opts.max_objects, max_instr_len=200, max_action_len=15,
                              enc_full_graph=True, fusion="dynamic", ignoreid=-100, detailed_output=False,
                              feat_dropout=0.4, batch=opts.batch, seed=opts.seed)

    episodes = pick_episodes(data, opts.scans, opts.per_scan)
    scans = sorted({item["scan"] for item, _, _ in episodes})
    views, objects, obj2vps = write_features(data, scans, work, args.image_feat_size, args.obj_feat_size,
                                             args.max_objects, opts.seed)
    vilmodel = duet_parity.import_duet(opts.duet_repo)
    config = duet_parity.duet_keys.finetune_config(SMALL)
    model = duet_parity.duet_model(vilmodel, config, opts.seed)
    spread_navigation_logits(model, opts.global_scale, opts.local_scale)
    config_path, weights = duet_parity.write_weights(model, config, work)

    duet = duet_run(opts.duet_repo, data, episodes, views, objects, obj2vps, model, args)
    ours, world = mic_run(opts.mic_build, data, episodes, config_path, weights, views, objects, args, work)
    scan_of = {f"{item['id']}_{j}": item["scan"] for item, j, _ in episodes}
    bad, stats = compare(duet, ours, lambda i, a, b: world.distance(scan_of[i], a, b))
    report = {"episodes": len(ours), "identical": len(ours) - len(bad), "mismatches": bad, "paths": dict(stats),
              "scans": scans, "work": work}
    print(json.dumps(report, indent=1))
    if opts.report:
        with open(opts.report, "w") as f:
            json.dump(report, f, indent=1)
    print(f"episodes identical: {len(ours) - len(bad)} / {len(ours)} ({stats['actions']} actions, "
          f"{stats['multi_hop_actions']} walking more than one hop; walked paths differ on "
          f"{stats['actions_path_differs']}; TL mic {stats['tl_mic']:.2f} m, DUET {stats['tl_duet']:.2f} m)")
    return 0 if not bad and len(ours) == len(duet) else 1


if __name__ == "__main__":
    sys.exit(main())
