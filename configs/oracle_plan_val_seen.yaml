# Paper Table 2 with the planners' upper bound: the no-model planner rows of
# paper_table2_offline.yaml beside `oracle-plan`, which writes W from ground
# truth (W_G: the target's annotated name and the goal viewpoint's CLIP room;
# W_S: one "go to the {room}" step per room change along the shortest path).
# The oracle-plan rows read ground truth and annotations and are marked so:
# they are the headroom a perfect language model would give this policy, not
# a result. Each row is compared with hli, paired by episode.
#   mic run configs/oracle_plan_val_seen.yaml --jobs 2
name: oracle_plan_val_seen
split: val_seen
max_actions: 15
defaults:
  perceiver: roasp-clip-labels     # the MiC authors' CLIP ViT-B/32 room and top-3 objects
  demo_selector: tfidf
  policy: explorer                 # training-free, CLIP labels only (grounds by box size)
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
