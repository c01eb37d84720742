"""The `python` perceiver in `mic run`: what it returns is what policies and the
episode record see; a wrong return type is the episode's error."""
import os

from mic_testing import cells, episodes, mic_run, write

HERE = os.path.dirname(os.path.abspath(__file__))


def experiment(tmp_path, perceiver):
    return write(tmp_path, "x.yaml", f"""
        name: x
        split: val_seen
        episodes: 10
        defaults: {{planner: [hli], policy: explorer,
                   perceiver: {{name: python, params: {{path: ["{HERE}"], {perceiver}}}}}}}
        """)


def test_perceptions_come_from_python(tmp_path):
    mic_run(experiment(tmp_path, 'class: "fixture_perceivers:CountsObjects", args: [many=4]'), tmp_path / "out",
            "--jobs", "2")
    (cell,) = cells(tmp_path / "out").values()
    rooms = set()
    for r in episodes(cell):
        assert not r["error"], r["error"]
        for step in r["steps"]:
            rooms.add(step["room"])
            assert all(label.startswith("object ") for label, score in step["objects"])
    assert rooms == {"kitchen", "hallway"}


def test_a_wrong_result_is_the_episodes_error(tmp_path):
    mic_run(experiment(tmp_path, 'class: "fixture_perceivers:Wrong"'), tmp_path / "out")
    (cell,) = cells(tmp_path / "out").values()
    for r in episodes(cell):
        assert "perceive() returned dict, expected mic.Perception" in r["error"], r["error"]
