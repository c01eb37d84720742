# configs/oracle_plan_val_seen.yaml with the annotations perceiver and an
# explorer that grounds by the annotated names: every row reads annotations
# (marked), so this is the planners' headroom for a policy that can see and
# name the objects, where the CLIP-only table shows none.
#   mic run configs/oracle_plan_annotations_val_seen.yaml --jobs 2
name: oracle_plan_annotations_val_seen
split: val_seen
max_actions: 15
defaults:
  # upper bound: the ten largest annotated objects in view, and no room (as in
  # explorer_val_seen.yaml), so W's rooms and W_S's room steps cannot be followed here
  perceiver: {name: annotations, params: {top_k: 10}}
  demo_selector: tfidf
  policy: {name: explorer, params: {object_names: annotations}}   # grounds by the annotated names
  seed: 0
matrix:
  planner:
    - [hli]
    - [hli, gosp-prior]
    - [hli, sodp-retrieval]
    - [hli, gosp-prior, sodp-retrieval]
    - [hli, {name: oracle-plan, params: {parts: [goal]}}]
    - [hli, {name: oracle-plan, params: {parts: [steps]}}]
    - [hli, oracle-plan]
baseline: hli
