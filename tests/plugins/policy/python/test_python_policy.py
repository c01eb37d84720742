"""The `python` policy in `mic run`: a Python port of the oracle walks the C++
oracle's trajectories; the oracle only when declared; bad results and
infrastructure errors handled as a C++ policy's (on ../shared/data)."""
import os

from mic_testing import cells, episodes, mic_run, read_bytes, write

HERE = os.path.dirname(os.path.abspath(__file__))


def experiment(tmp_path, policy, count=25):
    return write(tmp_path, "x.yaml", f"""
        name: x
        split: val_seen
        episodes: {count}
        defaults: {{planner: [hli], perceiver: none, policy: oracle}}
        matrix:
          policy: [oracle, {{name: python, params: {{path: ["{HERE}"], {policy}}}}}]
        """)


def test_a_python_oracle_walks_as_the_cpp_oracle(tmp_path):
    mic_run(experiment(tmp_path, 'class: "fixture_policies:ShortestPath", reads_oracle: true'), tmp_path / "out",
            "--jobs", "2")
    found = cells(tmp_path / "out")
    cpp = next(d for n, d in found.items() if "python" not in n)
    py = next(d for n, d in found.items() if "python" in n)
    assert read_bytes(os.path.join(cpp, "submission.json")) == read_bytes(os.path.join(py, "submission.json"))
    rows = [line for line in open(tmp_path / "out" / "table.md") if "python" in line]
    assert rows and "(oracle)" in rows[0]


def test_the_oracle_only_when_declared(tmp_path):
    p = mic_run(experiment(tmp_path, 'class: "fixture_policies:Undeclared"'), tmp_path / "out", check=False)
    assert p.returncode == 1 and "reads_oracle: true" in p.stderr, p.stderr


def test_a_wrong_result_is_the_episodes_error(tmp_path):
    mic_run(experiment(tmp_path, 'class: "fixture_policies:ReturnsNothing"', count=5), tmp_path / "out")
    py = next(d for n, d in cells(tmp_path / "out").items() if "python" in n)
    for r in episodes(py):
        assert "act() returned NoneType, expected mic.Action" in r["error"], r["error"]


def test_an_infrastructure_error_leaves_episodes_unfinished(tmp_path):
    p = mic_run(experiment(tmp_path, 'class: "fixture_policies:ServerDown"', count=5), tmp_path / "out", check=False)
    assert p.returncode == 1 and "model server unreachable" in p.stderr, p.stderr
    py = next(d for n, d in cells(tmp_path / "out").items() if "python" in n)
    assert episodes(py) == []
