"""examples/python_planner and examples/python_policy run as their READMEs say
(on fewer episodes), and the Python keyword planner finds W_G in every
instruction that names one of its objects."""
import os
import re

import mic
from mic_testing import DATA, SOURCE, cells, episodes, mic_run, write


def shortened(example, count):
    """The example's matrix on `count` episodes, its paths made absolute."""
    text = open(os.path.join(SOURCE, "examples", example, "matrix.yaml")).read()
    text = re.sub(r"^episodes: .*$", f"episodes: {count}", text, flags=re.M)
    return text.replace(f"path: [examples/{example}]", f"path: [{os.path.join(SOURCE, 'examples', example)}]")


def test_the_python_planner_example(tmp_path):
    yaml = write(tmp_path, "m.yaml", shortened("python_planner", 20))
    out = tmp_path / "out"
    p = mic_run(yaml, out, "--jobs", "2")
    assert "hli+python" in p.stdout
    found = cells(out)
    assert len(found) == 3
    for name, cell in found.items():
        records = episodes(cell)
        assert len(records) == 20 and not any(r["error"] for r in records)
        if "python" in name:
            goals = [r["w"]["goal"] for r in records]
            assert sum(g["source"] == "keyword" for g in goals) >= 5
            rooms = {g["room"] for g in goals if g["object"]}
            assert rooms == {""} if "mention_room=false" in name else "" not in rooms


def test_the_keyword_planner_in_python_directly():
    import sys
    sys.path.insert(0, os.path.join(SOURCE, "examples", "python_planner"))
    from keyword_planner import KeywordPlanner
    planner = KeywordPlanner({"mention_room": True}, None)
    for text, goal in [("Empty the washing machine on level one", ("washing machine", "laundry room")),
                       ("Clean the towels in the bathroom", ("towel", "bathroom")),
                       ("Go up the stairs", ("", ""))]:
        w = mic.Instruction()
        view = mic.EpisodeView()
        view.instruction = text
        planner.begin_episode(view, w, [])
        assert (w.goal.object, w.goal.room) == goal


def test_the_python_policy_example(tmp_path):
    yaml = write(tmp_path, "m.yaml", shortened("python_policy", 20))
    mic_run(yaml, tmp_path / "out", "--jobs", "2")
    found = cells(tmp_path / "out")
    py = next(d for n, d in found.items() if "python" in n)
    records = episodes(py)
    assert len(records) == 20 and not any(r["error"] for r in records)
    assert all(r["end_reason"] == "stop" for r in records)
    assert any(len(r["trajectory"]) > 2 for r in records)
