# Baselines: the training-free explorer with every perceiver and
# demonstration selector that runs without model weights, against a seeded
# random walk (3 seeds, averaged) and the shortest-path oracle. Rows that
# read ground truth (oracle) or object annotations are marked in the table:
# they are upper bounds, not results.
# Not here because they need files this data does not ship: the roasp-clip
# perceiver (CLIP view features) and the sentence-embedding selector (a
# TorchScript Sentence-BERT); add them to the axes once you have those.
name: baselines
split: val_seen
max_actions: 15
defaults:
  planner: [hli, gosp-prior, sodp-retrieval]
  perceiver: roasp-clip-labels
  demo_selector: tfidf
  policy: explorer
  seed: 0
matrix:
  perceiver: [roasp-clip-labels, {name: annotations, params: {top_k: 10}}, none]
  demo_selector: [tfidf, glove, fixed, random]
include:
  - {policy: random, seed: 0}
  - {policy: random, seed: 1}
  - {policy: random, seed: 2}
  - {policy: oracle}
