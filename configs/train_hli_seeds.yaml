# mic train configs/train_hli_seeds.yaml --threads 1
# The HLI rows of the learned policy with two seeds per perception setting,
# tabled as mean +- sample std by `mic run`. The seed-0 cells are
# configs/train_hli_names.yaml and configs/train_hli.yaml (same training
# hash: their finished models are reused, not retrained).
name: train_hli_seeds
description: learned policy, HLI planner setting, two seeds, annotated names and CLIP labels only
split: val_seen
max_actions: 15
defaults:
  planner: [hli]
  perceiver: roasp-clip-labels
  policy:
    name: learned
    params: {object_names: annotations, rounds: 6, updates: 400, batch_size: 64, warmup: 150, dagger_episodes: 800,
             val_episodes: 500, budget_minutes: 28}
  seed: 0
matrix:
  policy.params.object_names: [annotations, none]
  seed: [0, 1]
