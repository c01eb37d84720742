"""The module `mic` on ../shared/data: the world, the core's environment and
stepper, evaluation equal to `mic eval`, runs and their results, C++ plugins."""
import json
import math
import os
import subprocess

import pytest

import mic
from mic_testing import CLI, DATA, SOURCE, write


@pytest.fixture(scope="module")
def world():
    return mic.World.load(data=DATA, splits=["val_seen"])


def test_the_world_holds_graphs_distances_and_objects(world):
    assert world.splits == {"val_seen": 1384}
    e = world.episodes("val_seen")[0]
    assert e.scan in world.scans() and e.path[0] in world.viewpoints(e.scan)
    start, goal = e.path[0], e.path[-1]
    path = world.shortest_path(e.scan, start, goal)
    assert path[0] == start and path[-1] == goal
    hops = sum(dict(world.neighbors(e.scan, a))[b] for a, b in zip(path, path[1:]))
    assert math.isclose(world.distance(e.scan, start, goal), hops)
    assert math.isclose(world.distance(e.scan, goal, start), hops)
    seen = [o.obj_id for o in world.objects(e.scan, goal)]
    assert e.obj_id in seen and world.object_name(e.scan, goal, e.obj_id)
    # what plugins see: the opaque episode key, never the official id (which names the target)
    assert e.view().instr_id == mic.episode_key(e.instr_id, 0) and not hasattr(e.view(), "path")
    assert e.view(7).instr_id == mic.episode_key(e.instr_id, 7) and "_" not in e.view().instr_id


def test_caches_go_to_a_temporary_folder_not_the_trees(world):
    # mic_testing's pytest_configure (issue 19): the world loaded above cached there.
    cache = os.path.realpath(os.environ["MIC_CACHE_DIR"])
    for tree in (SOURCE, os.path.dirname(os.path.dirname(CLI))):  # the source tree; build/bin/mic's build tree
        tree = os.path.realpath(tree)
        assert os.path.commonpath([cache, tree]) != tree, (cache, tree)
    assert os.path.isdir(os.path.join(cache, "world-v2"))


def shortest_path_submission(world):
    env = mic.Environment(world, max_actions=15)
    entries = []
    for e in world.episodes("val_seen"):
        env.reset(e)
        for vp in world.shortest_path(e.scan, e.path[0], e.path[-1])[1:]:
            assert vp in [c.viewpoint for c in env.observe().candidates]
            assert env.step(mic.Action.move(vp)) == ""
        assert env.step(mic.Action.stop(e.obj_id)) == "" and env.done and env.end_reason == "stop"
        entries.append(dict(env.submission_entry(), instr_id=e.instr_id))
    return entries


def test_seen_graph_moves_walk_back_through_viewpoints_stood_on(world):
    with pytest.raises(ValueError, match="seen_graph"):
        mic.Environment(world, moves="everywhere")
    # Along the goal path and back to the start by one global move: on the
    # seen graph the walk retraces viewpoints stood on, and is never shorter
    # than the house's shortest path.
    for e in world.episodes("val_seen")[:20]:
        lengths = {}
        for moves in ("shortest_path", "seen_graph"):
            env = mic.Environment(world, moves=moves)
            env.reset(e)
            for vp in e.path[1:]:
                assert env.step(mic.Action.move(vp)) == ""
            assert env.step(mic.Action.stop_at(e.path[0], -1)) == ""
            walked = [p[0] for p in env.trajectory]
            assert walked[-1] == e.path[0] and env.actions_taken == len(e.path) - 1
            back = walked[len(e.path) - 1:]
            if moves == "seen_graph":
                assert set(back) <= set(e.path), (e.instr_id, back)
            lengths[moves] = sum(world.distance(e.scan, a, b) for a, b in zip(back, back[1:]))
        assert lengths["seen_graph"] >= lengths["shortest_path"] - 1e-9


def test_the_environment_and_evaluate_match_mic_eval(world, tmp_path):
    entries = shortest_path_submission(world)
    report = mic.evaluate_entries(world, "val_seen", entries)
    assert report.episodes == 1384 and round(report.metrics["SR"], 2) == 99.49  # as the README says
    path = tmp_path / "submission.json"
    path.write_text(json.dumps(entries))
    cli = subprocess.run([CLI, "eval", "--data", DATA, "--split", "val_seen", "--submission", str(path), "--json",
                          "--per-episode", str(tmp_path / "per.json")], capture_output=True, text=True, check=True)
    assert mic.evaluate(world, "val_seen", str(path)).metrics == json.loads(cli.stdout)
    assert report.per_episode == json.loads((tmp_path / "per.json").read_text())


def test_a_subset_scores_with_subset_true_as_mic_eval_subset(world, tmp_path):
    entries = shortest_path_submission(world)[::7]  # 198 of 1,384
    path = tmp_path / "subset.json"
    path.write_text(json.dumps(entries))
    with pytest.raises(RuntimeError, match="missing 1186 of 1384"):
        mic.evaluate(world, "val_seen", str(path))
    report = mic.evaluate(world, "val_seen", str(path), subset=True)
    assert (report.episodes, report.split_episodes) == (len(entries), 1384)
    assert [e["instr_id"] for e in report.per_episode] == [e["instr_id"] for e in entries]
    assert all(e["scan"] for e in report.per_episode)
    cli = subprocess.run([CLI, "eval", "--data", DATA, "--split", "val_seen", "--submission", str(path), "--json",
                          "--subset"], capture_output=True, text=True, check=True)
    assert report.metrics == json.loads(cli.stdout)
    assert f"subset: {len(entries)} of the 1384 instructions of val_seen scored" in cli.stderr


def test_w_is_edited_in_place():
    w = mic.Instruction()
    w.steps = [mic.Step("leave the room", "me")]
    w.steps.append(mic.Step("stop at the sofa", "me"))
    w.goal.object = "sofa"
    w.goal.landmarks = ["lamp"]
    assert w.join() == "\n".join(["", "Goal: The target object is a sofa. Objects near it: lamp.",
                                   "Step 1: leave the room", "Step 2: stop at the sofa"]).lstrip("\n")
    with pytest.raises(TypeError):
        w.steps.append("not a step")


def test_prompt_records_carry_an_answers_token_counts_and_cost():
    c = mic.LmCompletion()
    assert (c.prompt_tokens, c.completion_tokens, c.cost, c.seconds) == (-1, -1, -1.0, 0.0)  # unknown, unpriced
    c.text, c.prompt_tokens, c.completion_tokens, c.cost, c.seconds = " sofa", 12, 2, 0.5, 0.25
    r = mic.PromptRecord.of("gosp/object", "Where?", c)
    assert (r.completion, r.cached, r.prompt_tokens, r.completion_tokens, r.cost, r.seconds) == (" sofa", False, 12, 2, 0.5, 0.25)
    plain = mic.PromptRecord("x", "p", "c")
    assert (plain.prompt_tokens, plain.completion_tokens, plain.cost) == (-1, -1, -1.0)
    assert mic.PromptRecord("x", "p", "c", True, prompt_tokens=3, completion_tokens=1).prompt_tokens == 3


def test_a_refused_action_says_why(world):
    env = mic.Environment(world)
    env.reset(world.episodes("val_seen")[0].instr_id)
    assert "not" in env.step(mic.Action.move("nowhere")) and env.done


EXPERIMENT = """
    name: small
    split: val_seen
    episodes: 16
    defaults: {planner: [hli, gosp-prior], perceiver: roasp-clip-labels, policy: explorer}
    matrix:
      policy: [explorer, oracle]
    """


def test_run_and_read_the_results(tmp_path):
    yaml = write(tmp_path, "small.yaml", EXPERIMENT)
    result = mic.run(yaml, jobs=2, out=str(tmp_path / "out"), data=DATA)
    assert result["exit_code"] == 0 and "| explorer |" in result["table"]
    table = mic.read_table(result["out"])
    rows = {r["cell"]: r for r in table["rows"]}
    assert set(rows) == {"explorer", "oracle"} and rows["oracle"]["marks"] == "(oracle)"
    assert rows["oracle"]["SR"] > 90 and rows["explorer"]["episodes"] == 16
    # No language model in these cells: the LM totals are there, and zero.
    assert result["lm"]["model"]["answers"] == result["lm"]["cache"]["answers"] == 0
    assert rows["explorer"]["lm_answers"] == 0 and result["cells"][0]["lm"]["model"]["calls"] == 0
    assert rows["explorer"]["lm_cost"] is None  # table.csv's lm_cost: empty when no answer is priced
    metrics = json.loads((tmp_path / "out" / rows["explorer"]["folder"] / "metrics.json").read_text())
    assert metrics["SPL"] == rows["explorer"]["SPL"]
    # Every metric with its 95% interval, as table.json holds it.
    lo, hi = rows["explorer"]["SPL_interval"]
    assert lo <= rows["explorer"]["SPL"] <= hi
    saved = json.loads((tmp_path / "out" / "table.json").read_text())
    assert table["json"] == saved and saved["rows"][0]["SPL"]["interval"] == [lo, hi]
    assert saved["options"]["intervals"] == {"by": "scan", "resamples": 2000, "seed": 0, "level": 0.95}
    records = mic.read_episodes(str(tmp_path / "out" / rows["explorer"]["folder"]))
    assert len(records) == 16 and all(r["w"]["goal"]["source"] == "gosp-prior" for r in records)


def test_an_agent_steps_as_mic_run_does(tmp_path, world):
    yaml = write(tmp_path, "small.yaml", EXPERIMENT)
    mic.run(yaml, jobs=1, out=str(tmp_path / "out"), data=DATA)
    explorer = next(r for r in mic.read_table(str(tmp_path / "out"))["rows"] if r["cell"] == "explorer")
    logged = {r["instr_id"]: r for r in mic.read_episodes(str(tmp_path / "out" / explorer["folder"]))}
    agent = mic.Agent(yaml, cell="explorer", data=DATA, world=world)
    for instr_id, record in logged.items():
        assert agent.run_episode(instr_id)["trajectory"] == record["trajectory"]
        st = agent.start(instr_id)  # the same episode, each action chosen from Python
        while st.sense():
            st.apply(st.act())
        result = st.result()
        assert result["trajectory"] == record["trajectory"] and result["pred_obj_id"] == record["pred_obj_id"]


def test_cpp_plugins_from_python(tmp_path, world):
    agent = mic.Agent(write(tmp_path, "small.yaml", EXPERIMENT), cell="explorer", data=DATA, world=world)
    hli, gosp_prior = agent.planners
    e = world.episodes("val_seen")[0]
    w = mic.Instruction()
    w.high_level = e.instruction
    w, prompts = gosp_prior.begin_episode(e.view(), w)
    assert w.goal.source == "gosp-prior" and w.goal.object
    assert all(p.source.startswith("gosp-prior") for p in prompts)
    env = mic.Environment(world)
    env.reset(e)
    obs = env.observe()
    perception = agent.perceiver.perceive(obs)
    assert perception.room and perception.objects
    agent.policy.begin_episode(e.view(), w)
    action = agent.policy.act(obs, perception, w)
    assert action.kind in (mic.Action.Kind.Move, mic.Action.Kind.Stop)


def test_a_python_plugin_runs_inside_python(tmp_path):
    # mic.run from a Python process: the plugin uses this interpreter (no second one), --jobs 2.
    write(tmp_path, "inline_planner.py", """
        import mic
        class Goal:
            def __init__(self, params, context):
                pass
            def begin_episode(self, episode, w, prompts):
                w.goal = mic.Goal(object="sofa", source="inline")
        """)
    yaml = write(tmp_path, "p.yaml", f"""
        name: p
        split: val_seen
        episodes: 8
        defaults: {{planner: [hli, {{name: python, params: {{class: "inline_planner:Goal", path: ["{tmp_path}"]}}}}],
                   perceiver: none, policy: explorer}}
        """)
    result = mic.run(yaml, jobs=2, out=str(tmp_path / "out"), data=DATA)
    assert result["exit_code"] == 0
    records = mic.read_episodes(result["cells"][0]["dir"])
    assert len(records) == 8 and all(r["w"]["goal"]["object"] == "sofa" and not r["error"] for r in records)


def test_a_language_model_from_python(tmp_path, world):
    answers = tmp_path / "answers.jsonl"
    answers.write_text(json.dumps({"prompt": "Where is the sofa?", "completion": " living room"}) + "\n")
    yaml = write(tmp_path, "lm.yaml", f"""
        name: lm
        split: val_seen
        lm_cache: {tmp_path / "cache.sqlite"}
        defaults: {{planner: [hli], perceiver: none, policy: explorer,
                   lm: {{name: replay, params: {{file: "{answers}"}}}}}}
        """)
    lm = mic.Agent(yaml, data=DATA, world=world).language_model()
    (answer,) = lm.complete([mic.LmRequest("Where is the sofa?")])
    assert answer.text == " living room"
    with pytest.raises(RuntimeError, match="replay"):  # not recorded: an error, never a guess
        lm.complete([mic.LmRequest("Where is the bed?")])


def test_the_experiment_axes_are_the_parsers(tmp_path):
    axes = {a["name"]: a for a in mic.experiment_axes()}
    assert list(axes)[:5] == ["planner", "perceiver", "demo_selector", "policy", "lm"]
    assert axes["max_actions"]["default"] == "15" and axes["max_actions"]["label"] == "max{}"
    assert axes["policy"]["default"] is None and axes["lm"]["hash"] == "cells that call a language model"
    # The training keys: config.json keeps the names results and models were keyed by.
    assert axes["training.r2r_per_path"]["config_key"] == "train_r2r"
    assert axes["training.synthetic_per_path"]["config_key"] == "train_synthetic"
    assert axes["training.r2r_per_path"]["hash"].startswith("cells with a trainable policy")
    assert axes["training.heldout_scans"]["default"] == "6" and axes["training.heldout_scans"]["label"] == "heldout{}"
    # The parser refuses an unknown axis listing exactly these names.
    yaml = write(tmp_path, "bad.yaml", "split: val_seen\ndefaults: {policy: explorer}\nmatrix: {bogus: [1]}\n")
    with pytest.raises(Exception) as error:
        mic.run(yaml, out=str(tmp_path / "out"), data=DATA, dry_run=True)
    assert "unknown axis 'bogus' (known: " + ", ".join(axes) + ", or KIND.params.NAME" in str(error.value)
