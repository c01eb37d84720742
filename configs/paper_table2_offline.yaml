# Paper Table 2 without a language model: the planner ablation
# HLI, HLI+GOSP, HLI+SODP, HLI+GOSP+SODP with the no-model stand-ins
# gosp-prior (target = codebook name in the instruction, room = its most
# common goal room in REVERIE train) and sodp-retrieval (W_S = the steps of
# the demonstration TF-IDF picks from the MiC set). Runs anywhere:
#   mic run configs/paper_table2_offline.yaml --jobs 2
# The LLM version (GOSP/SODP asking GPT-2) is paper_table2.yaml.
name: paper_table2_offline
split: val_seen
max_actions: 15
defaults:
  perceiver: roasp-clip-labels     # the MiC authors' CLIP ViT-B/32 room and top-3 objects
  demo_selector: tfidf
  policy: explorer                 # training-free: acts on W's target, room and steps
  seed: 0
matrix:
  planner:
    - [hli]
    - [hli, gosp-prior]
    - [hli, sodp-retrieval]
    - [hli, gosp-prior, sodp-retrieval]
