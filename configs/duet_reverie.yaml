# mic train configs/duet_reverie.yaml --device cuda     (then: mic run configs/duet_reverie.yaml)
# DUET (Chen et al., CVPR 2022; cshizhe/VLN-DUET), the policy MiC fine-tunes,
# with the HLI planner (W = W_I, DUET's own text input), fine-tuned inside
# mic from DUET's pretrained checkpoint with DUET's recipe and the paper's
# schedule (the duet policy's defaults: train_alg dagger, dagger_sample
# sample, ml_weight 0.2, feat_dropout 0.4, AdamW lr 1e-5, batch 4, 30,000
# iterations, model selection on val_seen every 1,000; see
# plugins/policy/duet/README.md, "Fine-tuning").
# DUET's files as published, placed under the data root (or give absolute paths):
#   duet/features/pth_vit_base_patch16_224_imagenet.hdf5                 (DUET: datasets/R2R/features/)
#   duet/features/obj.avg.top3.min80_vit_base_patch16_224_imagenet.hdf5  (DUET: datasets/REVERIE/features/)
#   duet/reverie_obj_model_config.json     (VLN-DUET: pretrain_src/config/reverie_obj_model_config.json)
#   duet/pretrained.safetensors            DUET's REVERIE pretraining checkpoint (model_step_*.pt), converted:
#       /usr/bin/python3 scripts/duet_checkpoint.py model_step_XXXX.pt <data>/duet/pretrained.safetensors
# None is on the project's machines: `mic run --dry-run` validates this file
# without them (it loads no plugin); a real run stops naming each missing
# file ("duet: parameter 'view_features': no such file or folder: <path>").
# To evaluate a finished DUET checkpoint instead of fine-tuning, replace
# init: by checkpoint: (the cell is then not trainable and never retrained).
name: duet_reverie
description: DUET fine-tuned from its pretrained checkpoint with W = W_I (HLI), DUET's recipe, the paper's schedule
split: val_seen
max_actions: 15
defaults:
  planner: [hli]
  perceiver: none
  policy:
    name: duet
    params: {model_config: duet/reverie_obj_model_config.json, init: duet/pretrained.safetensors,
             view_features: duet/features/pth_vit_base_patch16_224_imagenet.hdf5,
             object_features: duet/features/obj.avg.top3.min80_vit_base_patch16_224_imagenet.hdf5}
  seed: 0
