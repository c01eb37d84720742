#!/usr/bin/python3
"""One fine-tuning update's loss: mic's duet trainer against DUET's own code.

  /usr/bin/python3 scripts/duet_loss_parity.py --duet-repo PATH [--mic-build build] [--data ../shared/data]
      [--batch 4] [--batches 3] [--seed 0] [--max-objects 3] [--loss-nav-3] [--work DIR] [--tol 1e-4]

Compares the teacher-forced losses of whole rollouts (DUET's
GMapObjectNavAgent.rollout(train_ml=1) with feedback 'teacher', the
rollout of `--train_alg imitation` and the first half of a DAgger
iteration): ml_loss (the fused logits' cross-entropy against
_teacher_action, plus the global and local ones with --loss-nav-3) and
og_loss (object grounding against _teacher_object), each summed over
steps and episodes and divided by the batch size, on the same episodes.

  * mic: `mic train` on an experiment with planner hli (W = W_I), perceiver
    none, policy duet with init: the weights, train_alg: imitation,
    lr: 0 (so every iteration sees the same weights), iters: --batches,
    log_every: 1. Its history.json gives each iteration's minibatch (drawn
    from mic's train split by the cell's seed) and its IL_loss / OG_loss.
  * DUET: ReverieObjectNavBatch over exactly that minibatch (batch_size =
    --batch, without --multi_endpoints: the goal is the annotated path's
    end, as in mic), on MatterSim (the real simulator build or mic's
    module, first on PYTHONPATH) and DUET's agent, unmodified.
  * the same small GlocalTextPathNavCMT with the same random weights
    (duet_parity.py), the same random features in DUET's HDF5 layout for
    every viewpoint of the REVERIE train and val_seen scans
    (duet_episode_parity.py), the same token ids; dropout off on both
    sides (DUET: eval(); mic: a config with dropout 0 and feat_dropout 0).
Exit 0 only when every batch's IL and OG losses agree within --tol; the
max difference is printed last.
"""
import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "duet_episode_support"))
import duet_episode_parity as episodes  # noqa: E402  (features, CPU-only DUET, stand-ins)
from duet_episode_parity import duet_parity, torch  # noqa: E402
from wordpiece import WordPiece  # noqa: E402


def train_items(data):
    """instr_id -> (item, instruction) of REVERIE train."""
    with open(os.path.join(data, "reverie", "REVERIE_train.json")) as f:
        items = json.load(f)
    out = {}
    for item in items:
        for j, instr in enumerate(item["instructions"]):
            out[f"{item['id']}_{j}"] = (item, instr)
    return out


def scans_of(data, splits):
    scans = set()
    for split in splits:
        with open(os.path.join(data, "reverie", f"REVERIE_{split}.json")) as f:
            scans.update(item["scan"] for item in json.load(f))
    return sorted(scans)


def first_val_seen_scan(data):
    """The scan of val_seen's first episode, the one `val_episodes: 1` validates."""
    with open(os.path.join(data, "reverie", "REVERIE_val_seen.json")) as f:
        return json.load(f)[0]["scan"]


def prepare(opts, data, vilmodel, model_config, scans, work):
    """Features, the model with random weights, its files; DUET's args for the rollout."""
    args = argparse.Namespace(image_feat_size=model_config["image_feat_size"], obj_feat_size=model_config["obj_feat_size"],
                              max_objects=opts.max_objects, max_instr_len=200, max_action_len=15,
                              enc_full_graph=True, fusion="dynamic", ignoreid=-100, detailed_output=False,
                              feat_dropout=0.0, loss_nav_3=opts.loss_nav_3, seed=opts.seed)
    views, objects, obj2vps = episodes.write_features(data, scans, work, args.image_feat_size, args.obj_feat_size,
                                                      args.max_objects, opts.seed)
    config = duet_parity.duet_keys.finetune_config(model_config)
    model = duet_parity.duet_model(vilmodel, config, opts.seed)
    episodes.spread_navigation_logits(model, -30.0, 1.0)  # moves and global moves, not only stops
    config_path, weights = duet_parity.write_weights(model, config, work)
    # Dropout off in mic's training mode: the same config with zero dropout.
    with open(config_path) as f:
        no_dropout = dict(json.load(f), hidden_dropout_prob=0.0, attention_probs_dropout_prob=0.0)
    config_path = os.path.join(work, "config_no_dropout.json")
    with open(config_path, "w") as f:
        json.dump(no_dropout, f, indent=1)
    return argparse.Namespace(args=args, model=model, config_path=config_path, weights=weights, views=views,
                              objects=objects, obj2vps=obj2vps)


def mic_train(opts, data, side, work):
    args = side.args
    params = {"model_config": side.config_path, "init": side.weights, "view_features": side.views,
              "object_features": side.objects,
              "image_feat_size": args.image_feat_size, "obj_feat_size": args.obj_feat_size,
              "max_objects": args.max_objects, "max_instr_len": args.max_instr_len, "device": "cpu",
              "train_alg": "imitation", "loss_nav_3": args.loss_nav_3, "feat_dropout": 0.0, "lr": 0.0,
              "batch_size": opts.batch, "iters": opts.batches, "log_every": 1, "val_episodes": 1}
    experiment = {"name": "duet_loss_parity", "split": "val_seen", "max_actions": 15,
                  "plugin_path": [os.path.join(os.path.abspath(opts.mic_build), "plugins")],
                  "defaults": {"planner": ["hli"], "perceiver": "none", "policy": {"name": "duet", "params": params},
                               "seed": opts.seed}}
    path, out = os.path.join(work, "experiment.yaml"), os.path.join(work, "mic_model")
    with open(path, "w") as f:
        json.dump(experiment, f)  # JSON is YAML
    subprocess.run([os.path.join(opts.mic_build, "bin", "mic"), "train", path, "--out", out, "--no-eval",
                    "--device", "cpu", "--threads", "1", "--data", data, "--cache-dir", os.path.join(work, "cache")],
                   check=True)
    with open(os.path.join(out, "history.json")) as f:
        return [(r["batch_ids"], r["IL_loss"][0], r["OG_loss"][0]) for r in json.load(f)]


def duet_loss(repo, data, items, ids, side):
    """DUET's teacher-forced rollout of one minibatch: (IL_loss, OG_loss) as agent.logs records them."""
    args, model, views, objects, obj2vps = side.args, side.model, side.views, side.objects, side.obj2vps
    sys.path.insert(0, os.path.join(repo, "map_nav_src"))
    from reverie.agent_obj import GMapObjectNavAgent
    from reverie.agent_base import BaseAgent
    from reverie.data_utils import ObjectFeatureDB
    from reverie.env import ReverieObjectNavBatch
    from utils.data import ImageFeaturesDB
    from models.model import VLNBert

    vocab = WordPiece(os.path.join(data, "tokenizers", "bert-base-uncased", "vocab.txt"))
    instr_data = []
    for instr_id in ids:
        item, instr = items[instr_id]
        instr_data.append({"scan": item["scan"], "path": item["path"], "heading": item["heading"],
                           "path_id": item["path_id"], "objId": item["objId"], "instr_id": instr_id,
                           "instruction": instr, "instr_encoding": vocab.encode(instr)[:args.max_instr_len]})
    env = ReverieObjectNavBatch(ImageFeaturesDB(views, args.image_feat_size), ObjectFeatureDB(objects, args.obj_feat_size),
                                instr_data, os.path.join(data, "connectivity"), obj2vps, batch_size=len(ids),
                                angle_feat_size=4, max_objects=args.max_objects, seed=args.seed, name="train")
    vln = VLNBert.__new__(VLNBert)  # as duet_episode_parity.py: no checkpoint file, no Hugging Face
    torch.nn.Module.__init__(vln)
    vln.args, vln.vln_bert, vln.drop_env = args, model, torch.nn.Dropout(p=args.feat_dropout)
    agent = GMapObjectNavAgent.__new__(GMapObjectNavAgent)
    BaseAgent.__init__(agent, env)
    agent.args, agent.vln_bert, agent.critic = args, vln, torch.nn.Identity()
    agent.scanvp_cands, agent.logs = {}, collections.defaultdict(list)
    agent.criterion = torch.nn.CrossEntropyLoss(ignore_index=args.ignoreid, reduction="sum")  # Seq2SeqAgent's
    agent.feedback, agent.loss = "teacher", 0
    vln.eval()
    with torch.no_grad():
        agent.rollout(train_ml=1.0, train_rl=False)
    return agent.logs["IL_loss"][0], agent.logs["OG_loss"][0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duet-repo", required=True)
    ap.add_argument("--mic-build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data"))
    ap.add_argument("--batch", type=int, default=4)
    ap.add_argument("--batches", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-objects", type=int, default=3)
    ap.add_argument("--loss-nav-3", action="store_true")
    ap.add_argument("--config", choices=["small", "full"], default="small",
                    help="full: DUET's reverie_obj_model_config.json (768 wide, 9+2+4 layers)")
    ap.add_argument("--tol", type=float, default=1e-4)
    ap.add_argument("--work", default="")
    opts = ap.parse_args(argv)
    episodes.cpu_only()
    data = os.path.abspath(opts.data)
    work = opts.work or tempfile.mkdtemp(prefix="duet_loss_parity_")
    os.makedirs(work, exist_ok=True)
    vilmodel = duet_parity.import_duet(opts.duet_repo)
    # The minibatches depend on the cell's seed and the split only: the small
    # run on features of every train scan gives them; the full-size run then
    # needs features of their scans (and of the validated val_seen episode's) only.
    side = prepare(opts, data, vilmodel, episodes.SMALL, scans_of(data, ["train", "val_seen"]), work)
    ours = mic_train(opts, data, side, work)
    if opts.config == "full":
        full = duet_parity.duet_keys.load_config(
            os.path.join(opts.duet_repo, "pretrain_src", "config", "reverie_obj_model_config.json"))
        items = train_items(data)
        scans = sorted({items[i][0]["scan"] for ids, _, _ in ours for i in ids} | {first_val_seen_scan(data)})
        work = os.path.join(work, "full")
        os.makedirs(work, exist_ok=True)
        side = prepare(opts, data, vilmodel, full, scans, work)
        ours = mic_train(opts, data, side, work)
    items = train_items(data)
    worst, rows = 0.0, []
    for ids, il, og in ours:
        d_il, d_og = duet_loss(opts.duet_repo, data, items, ids, side)
        diff = max(abs(il - d_il), abs(og - d_og))
        worst = max(worst, diff)
        rows.append({"ids": ids, "mic": {"IL_loss": il, "OG_loss": og}, "duet": {"IL_loss": d_il, "OG_loss": d_og},
                     "max_abs_diff": diff})
    print(json.dumps({"batches": rows, "work": work, "config": opts.config, "loss_nav_3": opts.loss_nav_3}, indent=1))
    ok = len(rows) == opts.batches and worst <= opts.tol
    print(f"{'OK' if ok else 'MISMATCH'}: {opts.config} config, {len(rows)} minibatches of {opts.batch}; "
          f"max difference {worst:.3g}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
