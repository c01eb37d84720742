# What the explorer's defaults were tuned on: val_seen and an evenly spaced
# slice of 1,500 REVERIE train instructions (the explorer is training-free,
# so train is as unseen to it as val_seen; val_unseen stays held out).
# Sweep a parameter by adding an axis, e.g.
#   policy.params.semantic_weight: [0, 0.5, 0.75, 1]
#   mic run configs/explorer_tuning.yaml --jobs 2
name: explorer_tuning
max_actions: 15
episodes: 1500
defaults:
  planner: [hli]
  demo_selector: tfidf
  policy: explorer
  seed: 0
matrix:
  split: [val_seen, train]
  perceiver: [{name: annotations, params: {top_k: 10}}, roasp-clip-labels]
  planner: [[hli], [hli, gosp-prior], [hli, gosp-prior, sodp-retrieval]]
