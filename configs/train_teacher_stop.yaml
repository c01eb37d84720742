# mic train configs/train_teacher_stop.yaml --threads 1
# Where the learned policy's teacher says STOP: wherever the target is in
# view (teacher_stop: visible, REVERIE's success) or only at the annotated
# path's end (path_end, DUET's teacher, the default), in both perception
# settings. The `path_end` cells are configs/train_hli_names.yaml and
# configs/train_hli.yaml (same hash: a finished model is reused, not retrained).
name: train_teacher_stop
description: learned policy, HLI planner setting, teacher STOP where the target is visible vs at the path end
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
  policy.params.teacher_stop: [visible, path_end]
