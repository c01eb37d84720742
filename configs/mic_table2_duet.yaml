# mic train configs/mic_table2_duet.yaml --device cuda     (then: mic run configs/mic_table2_duet.yaml)
# Paper Table 2 with the paper's policy: DUET fine-tuned once per row on
# W = [W_I, W_G, W_S] of that row's planners (HLI, HLI+GOSP, HLI+SODP,
# HLI+GOSP+SODP), as MiC fine-tunes, each from DUET's pretrained checkpoint
# with DUET's recipe and the paper's schedule (lr 1e-5, batch 4, 30,000
# iterations, best model by val_seen SPL; plugins/policy/duet/README.md).
# GOSP and SODP prompt a language model for every training episode too
# (every prompt and answer is cached, so a re-run or the evaluation asks
# nothing again): here an OpenAI-compatible server (MiC prompted GPT-3;
# llama.cpp, vLLM or a hosted API; OPENAI_API_KEY when it needs a key), or
# GPT-2 in libtorch as configs/paper_table2.yaml, given on the command line:
#   --lm '{name: gpt2, params: {model_dir: models/gpt2-xl}}'
# DUET's files, under the data root (see configs/duet_reverie.yaml for where
# DUET publishes them and the converter command):
#   duet/features/pth_vit_base_patch16_224_imagenet.hdf5
#   duet/features/obj.avg.top3.min80_vit_base_patch16_224_imagenet.hdf5
#   duet/reverie_obj_model_config.json
#   duet/pretrained.safetensors
# None is on the project's machines: `mic run --dry-run` validates this file
# without them; a real run stops naming each missing file.
name: mic_table2_duet
split: val_seen
max_actions: 15
defaults:
  perceiver: roasp-clip-labels
  demo_selector: tfidf             # the paper uses Sentence-BERT: sentence-embedding with a TorchScript encoder
  policy:
    name: duet
    params: {model_config: duet/reverie_obj_model_config.json, init: duet/pretrained.safetensors,
             view_features: duet/features/pth_vit_base_patch16_224_imagenet.hdf5,
             object_features: duet/features/obj.avg.top3.min80_vit_base_patch16_224_imagenet.hdf5}
  lm: {name: openai, params: {base_url: "http://127.0.0.1:8080/v1"}}
  seed: 0
matrix:
  planner:
    - [hli]
    - [hli, gosp]
    - [hli, sodp]
    - [hli, gosp, sodp]
