# mic train configs/train_synthetic.yaml --threads 1
# The HLI cells of configs/train_hli_seeds.yaml (the same policy
# parameters, both perception settings, two seeds) with synthetic REVERIE-style training
# episodes added: `training: {synthetic_per_path: 2}` makes up to two per training path
# (core/training/synthetic_episodes.hpp: another object at the goal, a new
# start 4-6 moves away, the annotator's room phrase). Compare the means with
# train_hli_seeds' (README, "More data").
name: train_synthetic
description: learned policy, HLI, two seeds per perception setting, with two synthetic episodes per training path
split: val_seen
max_actions: 15
training: {synthetic_per_path: 2}   # synthetic episodes per training path, for the trained policy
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
