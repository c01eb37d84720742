# mic train configs/train_hli_names.yaml --threads 2
# The learned policy with the annotated object names (object_names:
# annotations; rows marked "(annotations)", as OSMaN's ground-truth objects
# are): the names of the objects in view here and toward each candidate, on
# top of the CLIP room and object labels. HLI planner setting; the selected
# model is scored on val_seen.
name: train_hli_names
description: learned policy, HLI planner setting, annotated object names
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
    params: {object_names: annotations, rounds: 6, updates: 400, batch_size: 64, warmup: 150, dagger_episodes: 800,
             val_episodes: 500, budget_minutes: 28}
  seed: 0
