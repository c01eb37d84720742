"""The `python` language model behind the gosp planner, through the core's
response cache; a wrong answer count is the episode's error."""
from mic_testing import cells, episodes, mic_run, write
import os

HERE = os.path.dirname(os.path.abspath(__file__))


def experiment(tmp_path, model):
    return write(tmp_path, "x.yaml", f"""
        name: x
        split: val_seen
        episodes: 5
        lm_cache: {tmp_path / "cache.sqlite"}
        defaults: {{planner: [hli, gosp], perceiver: none, policy: explorer,
                   lm: {{name: python, params: {{path: ["{HERE}"], class: "{model}"}}}}}}
        """)


def test_gosp_asks_a_python_model(tmp_path):
    mic_run(experiment(tmp_path, "fixture_models:Answers"), tmp_path / "out", "--jobs", "2")
    (cell,) = cells(tmp_path / "out").values()
    for r in episodes(cell):
        assert not r["error"], r["error"]
        assert (r["w"]["goal"]["object"], r["w"]["goal"]["room"]) == ("sofa", "living room")
        assert [p["completion"] for p in r["prompts"]] == [" sofa.", " living room."]
        # The model's token counts reach each prompt and the episode's totals.
        assert [p["prompt_tokens"] for p in r["prompts"]] == [len(p["prompt"].split()) for p in r["prompts"]]
        assert [p["completion_tokens"] for p in r["prompts"]] == [2, 2]
        lm = r["lm"]
        assert lm["model"]["answers"] + lm["cache"]["answers"] == 2
        assert lm["model"]["prompt_tokens"] + lm["cache"]["prompt_tokens"] == sum(p["prompt_tokens"] for p in r["prompts"])


def test_a_wrong_number_of_completions_is_an_error(tmp_path):
    mic_run(experiment(tmp_path, "fixture_models:TooFew"), tmp_path / "out")
    (cell,) = cells(tmp_path / "out").values()
    for r in episodes(cell):
        assert "complete() returned 0 completions for 1 requests" in r["error"], r["error"]
