# Paper Table 3 without a language model: the baseline against a static plan
# (the retrieved demonstration's steps, fixed for the episode). Dynamic
# planning re-asks a model at every room change, so it has no offline
# stand-in: run paper_table3.yaml for that row.
name: paper_table3_offline
split: val_seen
max_actions: 15
defaults:
  perceiver: roasp-clip-labels
  demo_selector: tfidf
  policy: explorer
  seed: 0
include:
  - {name: baseline, planner: [hli]}
  - {name: static, planner: [hli, gosp-prior, sodp-retrieval]}
