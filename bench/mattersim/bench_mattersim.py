#!/usr/bin/env python3
"""States per second of mic's `MatterSim` module against the real
Matterport3DSimulator's Python module, on the same action sequences: the
reference walks of tests/python/data/mattersim_walks.npz (every setting,
batches of 8, and DUET's 36-view sweep), replayed through each module.

    PYTHONPATH=build/python /usr/bin/python3 bench/mattersim/bench_mattersim.py \\
        --mattersim /work/ext/mattersim-build/build --data ../shared/data

Two passes each, best of --repeat: `step` is newEpisode/makeAction and
getState only; `read` also reads every field of every state and navigable
location (what scripts/mattersim_reference.py's replay() does). Each module
runs in its own process (both are named MatterSim).
"""
import argparse
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))


def steps_only(MatterSim, connectivity, ref, reference):
    """replay() without reading the states: the simulator's own cost."""
    meta = json.loads(str(ref["meta"]))
    settings, scans, vocab = meta["settings"], meta["scans"], meta["vocab"]
    sims, env, act, states = {}, 0, 0, 0
    starts = [(scans[s], int(v)) for s, v in zip(ref["start_scan"], ref["start_vp"])]
    heads, elevs = ref["start_heading"].tolist(), ref["start_elevation"].tolist()
    index, ah, ae = ref["act_index"].tolist(), ref["act_heading"].tolist(), ref["act_elevation"].tolist()
    for setting_index, steps in meta["episodes"]:
        _, discretized, restricted, camera, limits, batch, _ = settings[setting_index]
        if setting_index not in sims:
            sims[setting_index] = reference.new_simulator(MatterSim, connectivity, discretized, restricted, camera, limits, batch)
        sim = sims[setting_index]
        b = starts[env:env + batch]
        sim.newEpisode([s for s, _ in b], [vocab[s][v] for s, v in b], heads[env:env + batch], elevs[env:env + batch])
        sim.getState()
        env += batch
        for _ in range(steps):
            sim.makeAction(index[act:act + batch], ah[act:act + batch], ae[act:act + batch])
            sim.getState()
            act += batch
        states += batch * (steps + 1)
    return states


def child(args):
    sys.path.insert(0, os.path.abspath(args.module_path))
    import importlib.util
    import numpy as np
    import MatterSim
    spec = importlib.util.spec_from_file_location("r", os.path.join(SOURCE, "scripts", "mattersim_reference.py"))
    reference = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reference)
    ref = np.load(os.path.join(SOURCE, "tests", "python", "data", "mattersim_walks.npz"))
    connectivity = os.path.join(os.path.abspath(args.data), "connectivity")
    steps_only(MatterSim, connectivity, ref, reference)  # warm: graphs loaded
    out = {"module": MatterSim.__file__}
    for name, run in (("step", lambda: steps_only(MatterSim, connectivity, ref, reference)),
                      ("read", lambda: len(reference.replay(MatterSim, connectivity, ref)["step"]))):
        best = None
        for _ in range(args.repeat):
            t = time.perf_counter()
            n = run()
            dt = time.perf_counter() - t
            best = dt if best is None or dt < best else best
        out[name] = {"states": n, "seconds": best}
    print(json.dumps(out))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mattersim", required=True, help="folder holding the real MatterSim module (its build folder)")
    ap.add_argument("--mic", default=os.path.join(SOURCE, "build", "python"), help="folder holding mic's MatterSim module")
    ap.add_argument("--data", required=True, help="the data root (its connectivity/ is the navGraphPath)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--module-path", help=argparse.SUPPRESS)  # the child process's module
    args = ap.parse_args()
    if args.module_path:
        return child(args)
    rows = {}
    for label, path in (("mic", args.mic), ("MatterSim", args.mattersim)):
        p = subprocess.run([sys.executable, __file__, "--mattersim", args.mattersim, "--data", args.data, "--repeat",
                            str(args.repeat), "--module-path", path], capture_output=True, text=True, check=True)
        rows[label] = json.loads(p.stdout)
    print("| module | pass | states | seconds | states/s | vs MatterSim |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name in ("step", "read"):
        base = rows["MatterSim"][name]["states"] / rows["MatterSim"][name]["seconds"]
        for label in ("mic", "MatterSim"):
            r = rows[label][name]
            rate = r["states"] / r["seconds"]
            print(f"| {label} | {name} | {r['states']} | {r['seconds']:.3f} | {rate:,.0f} | {rate / base:.2f}x |")
    for label in rows:
        print(f"{label}: {rows[label]['module']}")


if __name__ == "__main__":
    main()
