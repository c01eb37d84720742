"""Helpers of the pytest suites (tests/python, tests/plugins/*/python): the
build's `mic` CLI, the data root, experiment files in temporary folders."""
import json
import os
import subprocess
import textwrap

CLI = os.environ["MIC_CLI"]
DATA = os.environ["MIC_DATA"]
SOURCE = os.environ["MIC_SOURCE_DIR"]


def write(folder, name, text):
    path = os.path.join(str(folder), name)
    with open(path, "w") as f:
        f.write(textwrap.dedent(text))
    return path


def mic_run(experiment, out, *args, check=True):
    """`mic run EXPERIMENT --out OUT ARGS...`; the completed process."""
    p = subprocess.run([CLI, "run", str(experiment), "--out", str(out), *args], capture_output=True, text=True,
                       timeout=600)
    if check and p.returncode != 0:
        raise AssertionError(f"mic run exited {p.returncode}\n{p.stdout}\n{p.stderr}")
    return p


def cells(out):
    """{cell name: its folder} of a finished run."""
    with open(os.path.join(str(out), "experiment.json")) as f:
        ex = json.load(f)
    return {c["name"]: os.path.join(str(out), c["folder"]) for c in ex["cells"]}


def episodes(cell_dir):
    with open(os.path.join(cell_dir, "episodes.jsonl")) as f:
        return [json.loads(line) for line in f if line.strip()]


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()
