#!/usr/bin/env python3
"""Records seeded walks and error cases of a MatterSim Python module, as the
reference mic's own `MatterSim` module is tested against
(tests/python/data/).

    python3 scripts/mattersim_reference.py --mattersim PATH_TO_MATTERSIM_BUILD \\
        --data ../shared/data --out tests/python/data/mattersim_walks.npz

PATH_TO_MATTERSIM_BUILD holds the real simulator's module (MatterSim*.so of
peteanderson80/Matterport3DSimulator built with rendering off). The walks:
batched episodes in several settings (discretized and continuous viewing
angles, restricted and unrestricted navigation, several cameras), each from
random scans, start viewpoints, headings and elevations, then random moves,
turns left and right and elevation changes; and DUET's 36-view sweep
(make_candidate). Every state is recorded: step, viewIndex, heading,
elevation, location and navigableLocations in order, with all their fields.
Viewpoint ids are interned per scan; floats are kept exactly (float64, and
float32 where MatterSim's value is a float32).

The test replays the recorded starts and actions through the module under
test (replay() below) and compares; the error cases are functions of the
module (ERROR_CASES) run on both.
"""
import argparse
import importlib
import json
import math
import os
import random
import sys

import numpy as np

# name: discretized, restricted navigation, camera (width, height, vfov), elevation limits or None, batch, policy
SETTINGS = [
    ("discrete_duet_camera", True, True, (640, 480, math.radians(60)), None, 8, "random"),
    ("continuous_default_camera", False, True, None, None, 8, "random"),
    ("continuous_unrestricted_limits", False, False, (200, 100, math.radians(45)), (math.radians(-40), math.radians(50)), 8, "random"),
    ("discrete_unrestricted", True, False, (320, 240, 0.8), None, 8, "random"),
    ("duet_sweep", True, True, (640, 480, math.radians(60)), None, 8, "sweep"),
]
EPISODES = {"random": 12, "sweep": 10}  # per setting
STEPS = {"random": 60, "sweep": 35}     # makeAction calls per episode
SEED = 26
RANDOM_EPISODE_SEED = 7  # the graphs' seed for newRandomEpisode (the first simulator of the process)


def new_simulator(MatterSim, connectivity, discretized, restricted, camera, limits, batch, seed=None):
    sim = MatterSim.Simulator()
    sim.setNavGraphPath(connectivity)
    sim.setRenderingEnabled(False)
    sim.setDiscretizedViewingAngles(discretized)
    sim.setRestrictedNavigation(restricted)
    if camera:
        sim.setCameraResolution(camera[0], camera[1])
        sim.setCameraVFOV(camera[2])
    if limits:
        assert sim.setElevationLimits(*limits)
    if seed is not None:
        sim.setSeed(seed)
    sim.setBatchSize(batch)
    sim.initialize()
    return sim


def included_viewpoints(connectivity, scans):
    out = {}
    for scan in scans:
        with open(os.path.join(connectivity, scan + "_connectivity.json")) as f:
            out[scan] = [r["image_id"] for r in json.load(f) if r["included"]]
    return out


def random_actions(rng, states, discretized):
    """A move (half the time), a turn left or right, an elevation change."""
    index, heading, elevation = [], [], []
    for s in states:
        n = len(s.navigableLocations)
        index.append(rng.randrange(1, n) if n > 1 and rng.random() < 0.5 else 0)
        heading.append(rng.choice([0.0, 1.0, -1.0]) * rng.uniform(0.05, 1.3))
        elevation.append(rng.choice([0.0, 0.0, 1.0, -1.0]) * rng.uniform(0.05, 0.7))
    return index, heading, elevation


def sweep_actions(t, batch):
    """DUET's make_candidate: from view 0, one heading step, and one up at each new row."""
    up = 1.0 if (t + 1) % 12 == 0 else 0.0
    return [0] * batch, [1.0] * batch, [up] * batch


class Recorder:
    """States flattened in visiting order, viewpoint ids interned per scan."""

    def __init__(self):
        self.vocab = {}  # scan -> [viewpoint ids]
        self.where = {}  # (scan, id) -> (vocab index, x, y, z)
        self.cols = {k: [] for k in ("step", "view", "heading", "elevation", "scan", "count")}
        self.nav = {k: [] for k in ("vp", "ix", "rel_heading", "rel_elevation", "rel_distance")}

    def intern(self, scan, vp):
        key = (scan, vp.viewpointId)
        if key not in self.where:
            ids = self.vocab.setdefault(scan, [])
            self.where[key] = (len(ids), vp.x, vp.y, vp.z)
            ids.append(vp.viewpointId)
        k, x, y, z = self.where[key]
        assert (x, y, z) == (vp.x, vp.y, vp.z), f"{scan} {vp.viewpointId}: position differs between states"
        return k

    def add(self, state, scan_index):
        c = self.cols
        c["step"].append(state.step)
        c["view"].append(state.viewIndex)
        c["heading"].append(state.heading)
        c["elevation"].append(state.elevation)
        c["scan"].append(scan_index)
        # location is navigableLocations[0] (the same object in MatterSim): recorded there
        assert state.navigableLocations[0].viewpointId == state.location.viewpointId
        c["count"].append(len(state.navigableLocations))
        for loc in state.navigableLocations:
            self.nav["vp"].append(self.intern(state.scanId, loc))
            self.nav["ix"].append(loc.ix)
            self.nav["rel_heading"].append(loc.rel_heading)
            self.nav["rel_elevation"].append(loc.rel_elevation)
            self.nav["rel_distance"].append(loc.rel_distance)


def record_walks(MatterSim, connectivity):
    with open(os.path.join(connectivity, "scans.txt")) as f:
        all_scans = f.read().split()
    starts_of = included_viewpoints(connectivity, all_scans)
    rng = random.Random(SEED)
    rec = Recorder()
    episodes, starts, actions = [], {k: [] for k in ("scan", "vp", "heading", "elevation")}, {k: [] for k in ("index", "heading", "elevation")}
    for setting_index, (name, discretized, restricted, camera, limits, batch, policy) in enumerate(SETTINGS):
        sim = new_simulator(MatterSim, connectivity, discretized, restricted, camera, limits, batch)
        for _ in range(EPISODES[policy]):
            scans = [rng.choice(all_scans) for _ in range(batch)]
            vps = [rng.choice(starts_of[s]) for s in scans]
            if policy == "sweep":
                headings, elevations = [0.0] * batch, [math.radians(-30)] * batch
            else:
                headings = [rng.uniform(-7.0, 13.0) for _ in scans]
                elevations = [rng.uniform(-1.3, 1.3) for _ in scans]
            sim.newEpisode(scans, vps, headings, elevations)
            episodes.append((setting_index, STEPS[policy]))
            starts["scan"] += [all_scans.index(s) for s in scans]
            starts["vp"] += [f"{s} {v}" for s, v in zip(scans, vps)]
            starts["heading"] += headings
            starts["elevation"] += elevations
            for t in range(STEPS[policy] + 1):
                states = sim.getState()
                for s in states:
                    rec.add(s, all_scans.index(s.scanId))
                if t == STEPS[policy]:
                    break
                a = sweep_actions(t, batch) if policy == "sweep" else random_actions(rng, states, discretized)
                for k, v in zip(("index", "heading", "elevation"), a):
                    actions[k] += v
                sim.makeAction(*a)
    # Start viewpoints through the vocabulary (a start is always a recorded location).
    start_vp = [rec.where[tuple(sv.split(" "))][0] for sv in starts["vp"]]
    xyz = {scan: [rec.where[(scan, vp)][1:] for vp in ids] for scan, ids in rec.vocab.items()}
    meta = {"settings": SETTINGS, "scans": all_scans, "vocab": rec.vocab, "xyz": xyz, "episodes": episodes}
    return {
        "meta": np.array(json.dumps(meta)),
        "start_scan": np.array(starts["scan"], np.uint8), "start_vp": np.array(start_vp, np.uint16),
        "start_heading": np.array(starts["heading"]), "start_elevation": np.array(starts["elevation"]),
        "act_index": np.array(actions["index"], np.uint8), "act_heading": np.array(actions["heading"]),
        "act_elevation": np.array(actions["elevation"]),
        "state_step": np.array(rec.cols["step"], np.uint16), "state_view": np.array(rec.cols["view"], np.uint8),
        "state_heading": np.array(rec.cols["heading"]), "state_elevation": np.array(rec.cols["elevation"]),
        "state_scan": np.array(rec.cols["scan"], np.uint8), "state_count": np.array(rec.cols["count"], np.uint8),
        "nav_vp": np.array(rec.nav["vp"], np.uint16), "nav_ix": np.array(rec.nav["ix"], np.uint16),
        "nav_rel_heading": np.array(rec.nav["rel_heading"]), "nav_rel_elevation": np.array(rec.nav["rel_elevation"]),
        "nav_rel_distance": np.array(rec.nav["rel_distance"], np.float32),
    }


def replay(MatterSim, connectivity, ref):
    """The recorded starts and actions through MatterSim; its states as record_walks stores them
    (viewpoints through the reference's vocabulary: an id outside it is -1)."""
    meta = json.loads(str(ref["meta"]))
    settings, scans, vocab = meta["settings"], meta["scans"], meta["vocab"]
    lookup = {scan: {vp: k for k, vp in enumerate(ids)} for scan, ids in vocab.items()}
    out = {k: [] for k in ("step", "view", "heading", "elevation", "scan", "count", "vp", "ix", "rel_heading",
                           "rel_elevation", "rel_distance", "x", "y", "z")}
    env, act, sims = 0, 0, {}
    for setting_index, steps in meta["episodes"]:
        _, discretized, restricted, camera, limits, batch, _ = settings[setting_index]
        if setting_index not in sims:
            sims[setting_index] = new_simulator(MatterSim, connectivity, discretized, restricted, camera, limits, batch)
        sim = sims[setting_index]
        e_scans = [scans[s] for s in ref["start_scan"][env:env + batch]]
        e_vps = [vocab[s][v] for s, v in zip(e_scans, ref["start_vp"][env:env + batch])]
        sim.newEpisode(e_scans, e_vps, [float(h) for h in ref["start_heading"][env:env + batch]],
                       [float(e) for e in ref["start_elevation"][env:env + batch]])
        env += batch
        for t in range(steps + 1):
            for s in sim.getState():
                out["step"].append(s.step)
                out["view"].append(s.viewIndex)
                out["heading"].append(s.heading)
                out["elevation"].append(s.elevation)
                out["scan"].append(scans.index(s.scanId))
                out["count"].append(len(s.navigableLocations))
                for loc in s.navigableLocations:
                    out["vp"].append(lookup[s.scanId].get(loc.viewpointId, -1))
                    for k in ("ix", "rel_heading", "rel_elevation", "rel_distance", "x", "y", "z"):
                        out[k].append(getattr(loc, k))
            if t == steps:
                break
            sl = slice(act, act + batch)
            sim.makeAction([int(i) for i in ref["act_index"][sl]], [float(h) for h in ref["act_heading"][sl]],
                           [float(e) for e in ref["act_elevation"][sl]])
            act += batch
    return {k: np.array(v) for k, v in out.items()}


def random_episodes(MatterSim, connectivity):
    """newRandomEpisode from the graphs' engine: run first in a fresh process (MatterSim seeds its
    graphs once, with the first simulator's seed)."""
    sim = new_simulator(MatterSim, connectivity, False, True, None, None, 6, seed=RANDOM_EPISODE_SEED)
    with open(os.path.join(connectivity, "scans.txt")) as f:
        scans = f.read().split()[:6]
    out = []
    for _ in range(4):
        sim.newRandomEpisode(scans)
        out.append([[s.location.viewpointId, s.heading, s.elevation] for s in sim.getState()])
    return out


# Error cases: each a function of (MatterSim, connectivity) returning a value; raising is recorded
# as [exception type, message].
def _sim(M, c, discretized=False, batch=1):
    return new_simulator(M, c, discretized, True, None, None, batch)


def _first(c):
    with open(os.path.join(c, "scans.txt")) as f:
        scan = f.read().split()[0]
    with open(os.path.join(c, scan + "_connectivity.json")) as f:
        records = json.load(f)
    return scan, [r["image_id"] for r in records if r["included"]], [r["image_id"] for r in records if not r["included"]]


def _excluded(c):
    with open(os.path.join(c, "scans.txt")) as f:
        for scan in f.read().split():
            with open(os.path.join(c, scan + "_connectivity.json")) as g:
                ex = [r["image_id"] for r in json.load(g) if not r["included"]]
            if ex:
                return scan, ex[0]
    raise RuntimeError("no excluded viewpoint in " + c)


def _start(M, c, discretized=False, batch=1, elevation=0.0):
    sim = _sim(M, c, discretized, batch)
    scan, vps, _ = _first(c)
    sim.newEpisode([scan] * batch, vps[:batch], [0.5] * batch, [elevation] * batch)
    return sim


def _state(sim):
    return [[s.step, s.viewIndex, s.heading, s.elevation, s.location.viewpointId, len(s.navigableLocations)]
            for s in sim.getState()]


def _uninitialized_action(M, c):
    sim = M.Simulator()
    sim.makeAction([0], [0.0], [0.0])


def _index_past_the_end(M, c):
    sim = _start(M, c)
    sim.makeAction([len(sim.getState()[0].navigableLocations)], [0.0], [0.0])


def _index_in_second_env(M, c):
    sim = _start(M, c, batch=2)
    sim.makeAction([0, 99], [0.0, 0.0], [0.0, 0.0])


def _negative_index(M, c):
    _start(M, c).makeAction([-1], [0.0], [0.0])


def _short_action_lists(M, c):
    _start(M, c, batch=2).makeAction([0], [0.0], [0.0])


def _short_episode_lists(M, c):
    scan, vps, _ = _first(c)
    _sim(M, c, batch=2).newEpisode([scan], [vps[0]], [0.0], [0.0])


def _unknown_viewpoint(M, c):
    scan, _, _ = _first(c)
    _sim(M, c).newEpisode([scan], ["0" * 32], [0.0], [0.0])


def _excluded_viewpoint(M, c):
    scan, vp = _excluded(c)
    _sim(M, c).newEpisode([scan], [vp], [0.0], [0.0])


def _unknown_scan(M, c):
    _sim(M, c).newEpisode(["notAScan"], ["0" * 32], [0.0], [0.0])


def _elevation_past_the_top_discretized(M, c):
    sim = _start(M, c, discretized=True, elevation=0.4)
    sim.makeAction([0], [0.0], [1.0])  # already looking up: stays at +30 degrees
    sim.makeAction([0], [0.0], [5.0])
    return _state(sim)


def _elevation_past_the_limits_continuous(M, c):
    sim = _start(M, c, elevation=2.0)
    first = _state(sim)
    sim.makeAction([0], [-20.0], [-5.0])
    return first + _state(sim)


def _elevation_limits(M, c):
    sim = M.Simulator()
    return [sim.setElevationLimits(-0.5, 0.5), sim.setElevationLimits(0.1, 0.5), sim.setElevationLimits(-0.5, 1.6),
            sim.setElevationLimits(-1.6, 0.5)]


def _settings_ignored_after_initialize(M, c):
    sim = _sim(M, c)
    sim.setBatchSize(3)
    sim.setDiscretizedViewingAngles(True)
    scan, vps, _ = _first(c)
    sim.newEpisode([scan], [vps[0]], [0.3], [0.2])
    return _state(sim)


def _getstate_before_episode(M, c):
    s = _sim(M, c, batch=2).getState()
    return [[x.step, x.viewIndex, x.heading, x.elevation, x.location is None, len(x.navigableLocations)] for x in s]


def _initialize_twice(M, c):
    sim = _sim(M, c)
    sim.initialize()
    return len(sim.getState())


def _states_are_live(M, c):
    sim = _start(M, c)
    before = sim.getState()[0]
    sim.makeAction([0], [0.3], [0.0])
    return [before.step, before.heading]


ERROR_CASES = {f.__name__[1:]: f for f in (
    _uninitialized_action, _index_past_the_end, _index_in_second_env, _negative_index, _short_action_lists,
    _short_episode_lists, _unknown_viewpoint, _excluded_viewpoint, _unknown_scan, _elevation_past_the_top_discretized,
    _elevation_past_the_limits_continuous, _elevation_limits, _settings_ignored_after_initialize,
    _getstate_before_episode, _initialize_twice, _states_are_live)}


def outcome(case, MatterSim, connectivity):
    try:
        return ["value", case(MatterSim, connectivity)]
    except Exception as e:  # the reference is what was raised, whatever it is
        return [type(e).__name__, str(e).splitlines()[0] if str(e) else ""]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mattersim", required=True, help="folder holding the MatterSim module to record (its build folder)")
    ap.add_argument("--data", required=True, help="the data root (its connectivity/ folder is the navGraphPath)")
    ap.add_argument("--out", required=True, help="the .npz file to write")
    args = ap.parse_args()
    sys.path.insert(0, os.path.abspath(args.mattersim))
    MatterSim = importlib.import_module("MatterSim")
    connectivity = os.path.join(os.path.abspath(args.data), "connectivity")
    randoms = random_episodes(MatterSim, connectivity)  # first: it seeds the graphs
    arrays = record_walks(MatterSim, connectivity)
    cases = {name: outcome(f, MatterSim, connectivity) for name, f in ERROR_CASES.items()}
    arrays["cases"] = np.array(json.dumps({"random_episodes": randoms, "cases": cases}))
    np.savez_compressed(args.out, **arrays)
    meta = json.loads(str(arrays["meta"]))
    used = {meta["scans"][s] for s in arrays["state_scan"]}
    print(f"{args.out}: {len(arrays['state_step'])} states, {len(arrays['nav_vp'])} navigable locations, "
          f"{len(used)} scans, {os.path.getsize(args.out)} bytes, module {MatterSim.__file__}")


if __name__ == "__main__":
    main()
