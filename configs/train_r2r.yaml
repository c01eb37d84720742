# mic train configs/train_r2r.yaml --threads 1
# The HLI cells of configs/train_hli_seeds.yaml (the same policy
# parameters, both perception settings, two seeds) with R2R navigation episodes added:
# `training: {r2r_per_path: 1}` adds the first instruction of every R2R train path in the
# training houses (fgr2r/R2R_train.json; 4,413 episodes, no target object)
# to the teacher-forced data. Compare the means with train_hli_seeds'
# (README, "More data").
name: train_r2r
description: learned policy, HLI, two seeds per perception setting, with one R2R instruction per R2R train path
split: val_seen
max_actions: 15
training: {r2r_per_path: 1}   # R2R train instructions per path, for the trained policy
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
