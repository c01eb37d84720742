# The Python keyword planner (keyword_planner.py, beside this file) against the
# hli baseline. Run from the repository root:
#   build/bin/mic run examples/python_planner/matrix.yaml --jobs 2
name: python_planner
split: val_seen
episodes: all
defaults: {planner: [hli], perceiver: roasp-clip-labels, policy: explorer}
matrix:
  planner:
    - [hli]
    - [hli, {name: python, params: {class: "keyword_planner:KeywordPlanner", path: [examples/python_planner]}}]
    - [hli, {name: python, params: {class: "keyword_planner:KeywordPlanner", path: [examples/python_planner],
                                    args: [mention_room=false]}}]
