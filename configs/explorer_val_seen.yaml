# The training-free explorer on val_seen for each perceiver and the no-model
# planner settings, grounding by box size alone or by the annotated object
# names, with a random walk and the shortest-path oracle for scale.
# `annotations` (perceiver) and `object_names: annotations` (explorer) read
# the REVERIE object annotations: upper bounds, marked "(annotations)" in the
# table; `oracle` reads ground truth.
#   mic run configs/explorer_val_seen.yaml --jobs 2
name: explorer_val_seen
split: val_seen
max_actions: 15
defaults:
  planner: [hli]
  perceiver: annotations
  demo_selector: tfidf
  policy: explorer
  seed: 0
matrix:
  # top_k 10: the upper bound reports the ten largest annotated objects (ROASP's CLIP labels are a top-3)
  perceiver: [{name: annotations, params: {top_k: 10}}, roasp-clip-labels]
  policy: [explorer, {name: explorer, params: {object_names: annotations}}]
  planner: [[hli], [hli, gosp-prior], [hli, gosp-prior, sodp-retrieval]]
include:
  - {perceiver: roasp-clip-labels, planner: [hli], policy: random}
  - {perceiver: roasp-clip-labels, planner: [hli], policy: oracle}
