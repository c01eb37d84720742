# mic train configs/train_hli_duet.yaml --threads 2
# The learned policy with DUET's image features (issue 18): per graph node
# the ViT view feature (the panorama of a visited node, the view toward a
# frontier), per visible object its feature, beside the CLIP labels and the
# target cues; no annotated names. The files are DUET's as published
# (cshizhe/VLN-DUET, datasets/REVERIE/features/), placed under the data root:
#   <data>/duet/features/pth_vit_base_patch16_224_imagenet.hdf5
#   <data>/duet/features/obj.avg.top3.min80_vit_base_patch16_224_imagenet.hdf5
# (or give absolute paths below). They are not on the project's machines:
# this config is validated in the test suite but was never trained here.
name: train_hli_duet
description: learned policy, HLI planner setting, CLIP labels and DUET's ViT view and object features
split: val_seen
max_actions: 15
defaults:
  planner: [hli]
  perceiver: roasp-clip-labels
  policy:
    name: learned
    params: {object_names: none, view_features: duet/features/pth_vit_base_patch16_224_imagenet.hdf5,
             image_feat_size: 768, object_features: duet/features/obj.avg.top3.min80_vit_base_patch16_224_imagenet.hdf5,
             rounds: 6, updates: 400, batch_size: 64, warmup: 150, dagger_episodes: 800, val_episodes: 500,
             budget_minutes: 28}
  seed: 0
