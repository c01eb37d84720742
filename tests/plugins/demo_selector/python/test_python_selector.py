"""The `python` demonstration selector behind sodp-retrieval."""
import os

from mic_testing import cells, episodes, mic_run, write

HERE = os.path.dirname(os.path.abspath(__file__))


def test_sodp_retrieval_takes_the_python_selectors_pick(tmp_path):
    yaml = write(tmp_path, "x.yaml", f"""
        name: x
        split: val_seen
        episodes: 5
        defaults: {{planner: [hli, sodp-retrieval], perceiver: none, policy: explorer,
                   demo_selector: {{name: python, params: {{path: ["{HERE}"], class: "fixture_selectors:OneDemo"}}}}}}
        """)
    mic_run(yaml, tmp_path / "out", "--jobs", "2")
    (cell,) = cells(tmp_path / "out").values()
    for r in episodes(cell):
        assert not r["error"], r["error"]
        assert [s["text"] for s in r["w"]["steps"]] == ["leave the room", "stop at the sofa"]
        assert {s["origin"] for s in r["w"]["steps"]} == {"sodp-retrieval/fixture #7"}
