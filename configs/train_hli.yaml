# mic train configs/train_hli.yaml --threads 2
# The learned policy (plugins/policy/learned), CLIP only: it perceives
# through the MiC authors' CLIP labels (room and top-3 objects per viewpoint)
# and the objects' ids, views and boxes, never their annotated names. HLI
# planner setting (W = [W_I]); the selected model is scored on val_seen.
# The model folder is printed (<cache>/models/learned-<hash>); `mic run` on
# the same cell finds it there by itself.
name: train_hli
description: learned policy, HLI planner setting, CLIP labels only
split: val_seen
max_actions: 15
defaults:
  planner: [hli]
  perceiver: roasp-clip-labels
  policy:
    name: learned
    # 6 rounds of 400 updates of 64 decisions (whole episodes, W encoded once
    # each), so that the cosine schedule ends where the training does; about
    # 25 min with one thread on the 2-core machine (budget_minutes: a round
    # that would end past 28 min does not start, for a loaded machine)
    params: {object_names: none, rounds: 6, updates: 400, batch_size: 64, warmup: 150, dagger_episodes: 800,
             val_episodes: 500, budget_minutes: 28}
  seed: 0
