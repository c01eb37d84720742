"""Python against C++ on the same work (bench/RESULTS.md, "Python"):

  explorer:  episodes/s of the explorer cell (hli+gosp-prior, roasp-clip-labels)
             stepped from Python through the module (mic.Agent(...).start: every
             sense/act/apply a call from Python), through the module's
             run_episode (the C++ loop), and by `mic run --jobs 1`, on the same
             episodes, the world loaded once beforehand in each case.
  planner:   the keyword planner in Python (examples/python_planner) against
             the same planner in C++ (examples/keyword_planner, built by hand
             as the command in RESULTS.md says) in one matrix, --jobs 1 and 2:
             the cells' summed planner time per episode, and the wall time.

Usage (from the repository root, Debian's python3, the build tree's module):
  PYTHONPATH=build/python /usr/bin/python3 bench/python/bench_python.py --episodes 400 --keyword-plugin-dir /tmp/kw
"""
import argparse
import json
import os
import subprocess
import tempfile
import time

import mic

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CLI = os.path.join(ROOT, "build", "bin", "mic")

EXPLORER = """
name: bench_explorer
split: val_seen
episodes: {n}
defaults: {{planner: [hli, gosp-prior], perceiver: roasp-clip-labels, policy: explorer}}
"""

PLANNERS = """
name: bench_planners
split: val_seen
episodes: {n}
plugin_path: [{plugin_dir}]
defaults: {{planner: [hli], perceiver: roasp-clip-labels, policy: explorer}}
matrix:
  planner:
    - [hli, keyword]
    - [hli, {{name: python, params: {{class: "keyword_planner:KeywordPlanner", path: [{example}]}}}}]
"""


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def mic_run(yaml, out, jobs):
    """Wall seconds of `mic run`, and its cells' summaries."""
    wall, _ = timed(lambda: subprocess.run([CLI, "run", yaml, "--out", out, "--jobs", str(jobs)], check=True,
                                           capture_output=True))
    with open(os.path.join(out, "experiment.json")) as f:
        folders = {c["name"]: c["folder"] for c in json.load(f)["cells"]}
    summaries = {}
    for name, folder in folders.items():
        with open(os.path.join(out, folder, "summary.json")) as f:
            summaries[name] = json.load(f)
        summaries[name]["dir"] = os.path.join(out, folder)
    return wall, summaries


def bench_explorer(tmp, n):
    yaml = os.path.join(tmp, "explorer.yaml")
    with open(yaml, "w") as f:
        f.write(EXPLORER.format(n=n))
    world = mic.World.load(splits=["val_seen"])
    agent = mic.Agent(yaml, world=world)
    ids = [r["instr_id"] for r in agent_ids(world, n)]
    agent.run_episode(ids[0])  # warm: plugin caches, GloVe

    def stepped(record=True):
        trajectories = []
        for i in ids:
            st = agent.start(i)
            while st.sense():
                st.apply(st.act())
            trajectories.append(st.result()["trajectory"] if record else None)
        return trajectories

    def best(fn):  # best of 3: the machine is shared, the minimum is the least disturbed
        return min((timed(fn) for _ in range(3)), key=lambda r: r[0])

    t_bare, _ = best(lambda: stepped(record=False))
    t_py, trajectories = best(stepped)
    t_cpp, records = best(lambda: [agent.run_episode(i) for i in ids])
    assert trajectories == [r["trajectory"] for r in records], "Python stepping walked elsewhere"
    runs = [mic_run(yaml, os.path.join(tmp, f"out_explorer{k}"), 1) for k in range(3)]
    wall = min(w for w, _ in runs)
    in_loop = min(next(iter(s.values()))["time"]["total_s"] for _, s in runs)
    print(f"explorer, {n} episodes, one thread:")
    print(f"  stepped from Python, no record        {n / t_bare:8.1f} ep/s  ({t_bare:.2f} s)")
    print(f"  stepped from Python + record (dict)   {n / t_py:8.1f} ep/s  ({t_py:.2f} s)")
    print(f"  module run_episode (C++ loop) + record{n / t_cpp:8.1f} ep/s  ({t_cpp:.2f} s)")
    print(f"  mic run --jobs 1, summed episode time {n / in_loop:8.1f} ep/s  ({in_loop:.2f} s; process wall {wall:.2f} s,")
    print("    world and plugins loaded, results written)")


def agent_ids(world, n):
    """The episodes a matrix with `episodes: n` runs: n evenly spaced over the split (as the runner picks them)."""
    eps = world.episodes("val_seen")
    n = min(n, len(eps))
    return [{"instr_id": eps[k * len(eps) // n].instr_id} for k in range(n)]


POLICIES = """
name: bench_policies
split: val_seen
episodes: {n}
defaults: {{planner: [hli, gosp-prior], perceiver: roasp-clip-labels, policy: explorer}}
matrix:
  policy: [explorer, {{name: python, params: {{class: "frontier_policy:NearestFrontier", path: [{example}]}}}}]
"""


def short(name):
    return "python" if "python" in name else name


def bench_gil(tmp, n):
    """A policy is called at every step: what --jobs 2 costs a Python policy
    (its calls wait for the interpreter lock) against a C++ one."""
    yaml = os.path.join(tmp, "policies.yaml")
    with open(yaml, "w") as f:
        f.write(POLICIES.format(n=n, example=os.path.join(ROOT, "examples", "python_policy")))
    print(f"policies, C++ explorer vs Python frontier policy, {n} episodes, summed policy time per episode:")
    for jobs in (1, 2):
        wall, summaries = mic_run(yaml, os.path.join(tmp, f"out_policies_{jobs}"), jobs)
        for name, s in summaries.items():
            per = 1e6 * s["time"]["policy_s"] / s["episodes"]
            total = 1e3 * s["time"]["total_s"] / s["episodes"]
            print(f"  --jobs {jobs} {short(name):10s} policy {per:8.1f} us/episode  episode {total:6.2f} ms")
        print(f"  --jobs {jobs} wall (both cells, world load included) {wall:.2f} s")


def bench_planners(tmp, n, plugin_dir):
    yaml = os.path.join(tmp, "planners.yaml")
    with open(yaml, "w") as f:
        f.write(PLANNERS.format(n=n, plugin_dir=plugin_dir, example=os.path.join(ROOT, "examples", "python_planner")))
    print(f"keyword planner, C++ vs Python, {n} episodes:")
    subs = {}
    for jobs in (1, 2):
        out = os.path.join(tmp, f"out_planners_{jobs}")
        wall, summaries = mic_run(yaml, out, jobs)
        for name, s in summaries.items():
            per = 1e6 * s["time"]["planner_s"] / s["episodes"]
            print(f"  --jobs {jobs} {short(name):12s} planner {per:8.1f} us/episode  SR {s['metrics']['SR']:.2f}")
            with open(os.path.join(s["dir"], "submission.json"), "rb") as f:
                subs.setdefault(jobs, []).append(f.read())
        print(f"  --jobs {jobs} wall (both cells, world load included) {wall:.2f} s")
    print("  C++ and Python submissions identical:", all(a == b for a, b in subs.values()))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=400)
    ap.add_argument("--keyword-plugin-dir", help="folder holding mic_planner_keyword.so (see RESULTS.md)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        bench_explorer(tmp, a.episodes)
        bench_gil(tmp, a.episodes)
        if a.keyword_plugin_dir:
            bench_planners(tmp, a.episodes, a.keyword_plugin_dir)


if __name__ == "__main__":
    main()
