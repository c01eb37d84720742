# mic train configs/train_smoke.yaml
# A few-minute check that training works end to end on the real data: a
# small model, 2 epochs over 800 train episodes, validation on 200 episodes
# per split. Not for reporting.
name: train_smoke
description: learned policy, reduced run for checking the pipeline
split: val_seen
episodes: 200
max_actions: 15
defaults:
  planner: [hli]
  perceiver: roasp-clip-labels
  policy:
    name: learned
    params: {epochs: 2, teacher_epochs: 1, train_episodes: 800, val_episodes: 200}
  seed: 0
