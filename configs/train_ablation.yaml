# mic train configs/train_ablation.yaml --threads 2
# The paper's Table 2 ablation with the learned policy, annotated-names
# setting: one model per planner row (+GOSP, +SODP, +GOSP+SODP with the
# no-model stand-ins gosp-prior / sodp-retrieval), two seeds each, as the
# paper trains each row. 6 trainings of up to ~30 min on 2 cores. The HLI
# row is configs/train_hli_seeds.yaml's annotations cells: the same setting
# (without SODP no planner asks the demo selector), but another training
# hash, as the defaults below name a demo selector.
name: train_ablation
description: learned policy per planner setting (no-model planner variants), 2 seeds
split: val_seen
max_actions: 15
defaults:
  perceiver: roasp-clip-labels
  demo_selector: tfidf
  policy:
    name: learned
    params: {object_names: annotations, rounds: 6, updates: 400, batch_size: 64, warmup: 150, dagger_episodes: 800,
             val_episodes: 500, budget_minutes: 28}
matrix:
  planner: [[hli], [hli, gosp-prior], [hli, sodp-retrieval], [hli, gosp-prior, sodp-retrieval]]
  seed: [0, 1]
exclude:
  - {planner: [hli]}  # configs/train_hli_seeds.yaml
