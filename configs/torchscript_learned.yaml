# The learned HLI models (configs/train_hli_names.yaml, configs/train_hli.yaml:
# the same cells, their finished models are loaded) beside their TorchScript
# exports run by policy/torchscript. Each export's row must equal its model's.
#   mic train configs/train_hli_names.yaml --threads 2   # logs "... into <cache>/models/learned-<hash>"
#   mic train configs/train_hli.yaml --threads 2
#   build/bin/mic-learned-export <the names folder> /tmp/mic_hli_names.pt
#   build/bin/mic-learned-export <the CLIP folder> /tmp/mic_hli_clip.pt
#   mic run configs/torchscript_learned.yaml --no-train --jobs 2
name: torchscript_learned
description: the learned HLI models in mic and exported to TorchScript, side by side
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
include:
  - name: torchscript-names
    policy: {name: torchscript, params: {model: /tmp/mic_hli_names.pt, object_names: annotations}}
  - name: torchscript-clip
    policy: {name: torchscript, params: {model: /tmp/mic_hli_clip.pt, object_names: none}}
