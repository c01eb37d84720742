"""mic's `MatterSim` module against the real Matterport3DSimulator: the
recorded walks replayed (data/mattersim_walks.npz, made by
scripts/mattersim_reference.py), its error cases, newRandomEpisode, what is
absent (images), and DUET's candidate generation (reverie/env.py
make_candidate) agreeing with mic's own Environment."""
import importlib.util
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import MatterSim
import mic
from mic_testing import DATA, SOURCE

CONNECTIVITY = os.path.join(DATA, "connectivity")
spec = importlib.util.spec_from_file_location("mattersim_reference", os.path.join(SOURCE, "scripts", "mattersim_reference.py"))
reference = importlib.util.module_from_spec(spec)
spec.loader.exec_module(reference)


@pytest.fixture(scope="module")
def ref():
    return np.load(os.path.join(os.path.dirname(__file__), "data", "mattersim_walks.npz"))


@pytest.fixture(scope="module")
def replayed(ref):
    return reference.replay(MatterSim, CONNECTIVITY, ref)


def test_the_module_is_mics():
    assert os.path.dirname(MatterSim.__file__) == os.path.dirname(os.path.dirname(mic.__file__))


def test_the_reference_is_large_enough(ref):
    meta = json.loads(str(ref["meta"]))
    assert len(ref["state_step"]) >= 20000
    assert len({meta["scans"][s] for s in ref["state_scan"]}) >= 30
    names = [s[0] for s in meta["settings"]]
    assert any(s[1] for s in meta["settings"]) and any(not s[1] for s in meta["settings"]), names


def test_replayed_walks_give_the_same_discrete_states(ref, replayed):
    for k in ("step", "view", "scan", "count"):
        np.testing.assert_array_equal(replayed[k], ref["state_" + k], err_msg=k)
    # navigableLocations: the same viewpoints in the same order, with the same ix
    np.testing.assert_array_equal(replayed["vp"], ref["nav_vp"])
    np.testing.assert_array_equal(replayed["ix"], ref["nav_ix"])


def test_replayed_walks_give_the_same_angles_and_distances(ref, replayed):
    for k in ("heading", "elevation"):
        np.testing.assert_allclose(replayed[k], ref["state_" + k], rtol=0, atol=1e-6, err_msg=k)
    for k in ("rel_heading", "rel_elevation", "rel_distance"):
        np.testing.assert_allclose(replayed[k], ref["nav_" + k], rtol=0, atol=1e-6, err_msg=k)


def test_replayed_walks_give_the_same_positions(ref, replayed):
    meta = json.loads(str(ref["meta"]))
    scans, xyz = meta["scans"], meta["xyz"]
    scan_of_nav = np.repeat(ref["state_scan"], ref["state_count"])
    expected = np.array([xyz[scans[s]][v] for s, v in zip(scan_of_nav, ref["nav_vp"])])
    got = np.stack([replayed["x"], replayed["y"], replayed["z"]], axis=1)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6)


# mic's message names the scan where MatterSim's says "map::at"; the type is the same.
MESSAGE_DIFFERS = {"unknown_scan"}


@pytest.mark.parametrize("name", sorted(reference.ERROR_CASES))
def test_error_cases_as_mattersim(ref, name):
    expected = json.loads(str(ref["cases"]))["cases"][name]
    got = reference.outcome(reference.ERROR_CASES[name], MatterSim, CONNECTIVITY)
    if name in MESSAGE_DIFFERS:
        assert got[0] == expected[0] and got[0] != "value", (got, expected)
        assert "notAScan" in got[1]
    elif got[0] == "TypeError":  # pybind11's signature listing names the module's own types
        assert got[0] == expected[0] and got[1] == expected[1]
    else:
        assert got == expected


def test_random_episodes_as_mattersim(ref):
    # In a fresh process: the graphs' engine is seeded once, by the first simulator.
    code = ("import json, importlib.util, sys, MatterSim; s = importlib.util.spec_from_file_location('r', sys.argv[1]); "
            "r = importlib.util.module_from_spec(s); s.loader.exec_module(r); "
            "print(json.dumps(r.random_episodes(MatterSim, sys.argv[2])))")
    p = subprocess.run([sys.executable, "-c", code, os.path.join(SOURCE, "scripts", "mattersim_reference.py"), CONNECTIVITY],
                       capture_output=True, text=True, timeout=300, check=True)
    assert json.loads(p.stdout) == json.loads(str(ref["cases"]))["random_episodes"]


def test_rendering_is_a_clear_error():
    sim = MatterSim.Simulator()
    with pytest.raises(RuntimeError, match="rendering is not available"):
        sim.setRenderingEnabled(True)
    with pytest.raises(RuntimeError, match=r"setRenderingEnabled\(False\)"):
        sim.initialize()  # rendering is MatterSim's default
    with pytest.raises(RuntimeError, match="depth"):
        sim.setDepthEnabled(True)
    sim.setDepthEnabled(False)
    sim.setRenderingEnabled(False)
    sim.setNavGraphPath(CONNECTIVITY)
    sim.initialize()
    state = sim.getState()[0]
    for image in ("rgb", "depth"):
        with pytest.raises(AttributeError, match="no rgb or depth"):
            getattr(state, image)
        assert not hasattr(state, image)


def test_a_bad_nav_graph_path_is_mattersims_error(tmp_path):
    sim = MatterSim.Simulator()
    sim.setRenderingEnabled(False)
    sim.setNavGraphPath(str(tmp_path))
    sim.initialize()
    with pytest.raises(ValueError, match="Could not open list of scans at: .*scans.txt"):
        sim.newEpisode(["17DRP5sb8fy"], ["5b9b2794954e4694a45fc424a8643081"], [0.0], [0.0])
    (tmp_path / "scans.txt").write_text("17DRP5sb8fy\n")
    with pytest.raises(ValueError, match="Could not open navigation graph file: .*17DRP5sb8fy_connectivity.json"):
        sim.newEpisode(["17DRP5sb8fy"], ["5b9b2794954e4694a45fc424a8643081"], [0.0], [0.0])


def duet_candidates(sim, scan, viewpoint):
    """DUET's make_candidate (reverie/env.py) without features: each neighbour's
    closest view of the 36 (in angular distance), its index in that view's
    navigableLocations, and its absolute heading and elevation."""
    adj = {}
    for ix in range(36):
        if ix == 0:
            sim.newEpisode([scan], [viewpoint], [0], [math.radians(-30)])
        elif ix % 12 == 0:
            sim.makeAction([0], [1.0], [1.0])
        else:
            sim.makeAction([0], [1.0], [0])
        state = sim.getState()[0]
        assert state.viewIndex == ix
        for j, loc in enumerate(state.navigableLocations[1:]):
            distance = np.sqrt(loc.rel_heading ** 2 + loc.rel_elevation ** 2)
            if loc.viewpointId not in adj or distance < adj[loc.viewpointId]["distance"]:
                adj[loc.viewpointId] = {"pointId": ix, "distance": distance, "idx": j + 1,
                                        "normalized_heading": state.heading + loc.rel_heading,
                                        "normalized_elevation": state.elevation + loc.rel_elevation}
    return adj


def test_duet_candidates_are_mics_environment_candidates():
    # DUET's new_simulator (utils/data.py), call for call
    sim = MatterSim.Simulator()
    sim.setNavGraphPath(CONNECTIVITY)
    sim.setRenderingEnabled(False)
    sim.setCameraResolution(640, 480)
    sim.setCameraVFOV(math.radians(60))
    sim.setDiscretizedViewingAngles(True)
    sim.setBatchSize(1)
    sim.initialize()
    world = mic.World.load(data=DATA, splits=["val_seen"])
    env = mic.Environment(world)
    checked = 0
    for e in world.episodes("val_seen")[:600:3]:
        env.reset(e.instr_id)
        obs = env.observe()
        adj = duet_candidates(sim, e.scan, obs.viewpoint)
        assert sorted(adj) == sorted(c.viewpoint for c in obs.candidates)
        for c in obs.candidates:
            assert c.view_index == adj[c.viewpoint]["pointId"], (e.instr_id, c.viewpoint)
            checked += 1
    assert checked > 500
