# mic train configs/train_smoke.yaml --out /tmp/smoke
# A few-minute check that training works end to end on the real data: 800
# train episodes, 2 rounds of 300 updates (teacher forcing, then DAgger on
# 400 rollouts), validation on 200 episodes per split. Not for reporting.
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
    params: {rounds: 2, updates: 300, warmup: 50, dagger_episodes: 400, train_episodes: 800, val_episodes: 200}
  seed: 0
