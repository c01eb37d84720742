# bench/report's 16-cell matrix: configs/explorer_val_seen.yaml (14 cells)
# plus two more seeds of its random walk, so that the report has a seed
# group (mean ± std) to draw. All 1,384 val_seen instructions per cell.
#   mic run bench/report/matrix16.yaml --jobs 2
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
  perceiver: [{name: annotations, params: {top_k: 10}}, roasp-clip-labels]
  policy: [explorer, {name: explorer, params: {object_names: annotations}}]
  planner: [[hli], [hli, gosp-prior], [hli, gosp-prior, sodp-retrieval]]
include:
  - {perceiver: roasp-clip-labels, planner: [hli], policy: random}
  - {perceiver: roasp-clip-labels, planner: [hli], policy: random, seed: 1}
  - {perceiver: roasp-clip-labels, planner: [hli], policy: random, seed: 2}
  - {perceiver: roasp-clip-labels, planner: [hli], policy: oracle}
