"""mic from Python: the REVERIE world, the core's environment and stepper, the
official evaluation, experiments and their results, and C++ plugins.

    import mic
    world = mic.World.load(splits=["val_seen"])
    print(mic.evaluate(world, "val_seen", "results/x/cell/submission.json").metrics)

Python plugins (planner, perceiver, demo selector, policy, language model) are
classes named in an experiment file, e.g.
``planner: {name: python, params: {class: my_pkg.planners:RegexGoal}}``; see the
README's "Python" section, libs/python/include/mic/python/bridge.hpp and
examples/python_planner/.
"""
import json as _json
import os as _os
import tempfile as _tempfile

from ._mic import *  # noqa: F401,F403
from ._mic import evaluate


def evaluate_entries(world, split, entries, subset=False):
    """Scores [{'instr_id', 'trajectory', 'predObjId'}] given as Python objects,
    through the same reader and checks as a submission file (subset: as
    mic.evaluate's)."""
    with _tempfile.TemporaryDirectory() as tmp:
        path = _os.path.join(tmp, "submission.json")
        with open(path, "w") as f:
            _json.dump(list(entries), f)
        return evaluate(world, split, path, subset)
