# mic train configs/train_hli.yaml
# The learned policy (plugins/policy/learned) trained by imitation on REVERIE
# train for the HLI planner setting (W = [W_I]); the selected model is scored
# on val_seen. The checkpoint folder is printed (<cache>/models/learned-<hash>);
# use it as the policy's `checkpoint` parameter in `mic run` experiments.
name: train_hli
description: learned policy, HLI planner setting
split: val_seen
max_actions: 15
defaults:
  planner: [hli]
  perceiver: roasp-clip-labels
  demo_selector: tfidf  # as train_ablation's HLI row, so that the two share one model
  policy: {name: learned, params: {epochs: 4, teacher_epochs: 3}}
  seed: 0
