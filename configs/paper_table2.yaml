# Paper Table 2: HLI, HLI+GOSP, HLI+SODP, HLI+GOSP+SODP, with GOSP and SODP
# prompting a language model (GPT-2 in libtorch). It needs the weights of a
# Hugging Face GPT-2 checkpoint (config.json + model.safetensors) in
# <data root>/models/gpt2-xl, or another folder set below or given on the
# command line (--lm '{name: gpt2, params: {model_dir: /models/gpt2}}'); without them the
# LLM cells stop with a message saying what is missing and where, and the
# HLI cell still runs. No weights? paper_table2_offline.yaml is the same
# table with the no-model planners.
#   mic run configs/paper_table2.yaml --jobs 2
# Every prompt and answer is cached (~/.cache/mic/lm_cache.sqlite): a re-run,
# or another table asking the same prompts, makes no model call.
name: paper_table2
split: val_seen
max_actions: 15
defaults:
  perceiver: roasp-clip-labels
  demo_selector: tfidf             # the paper uses Sentence-BERT: sentence-embedding with a TorchScript encoder
  policy: explorer
  lm: {name: gpt2, params: {model_dir: models/gpt2-xl}}
  seed: 0
matrix:
  planner:
    - [hli]
    - [hli, gosp]
    - [hli, sodp]
    - [hli, gosp, sodp]
