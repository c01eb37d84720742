# mic train configs/train_ablation.yaml
# One learned model per planner setting, as the paper trains each ablation
# row: HLI, HLI+GOSP(-prior), HLI+GOSP(-prior)+SODP(-retrieval). The no-model
# planner variants make the rows trainable without a language model; with an
# LM configured, gosp/sodp rows train the same way (their answers are cached).
# The TF-IDF selector feeds sodp-retrieval (Sentence-BERT weights are not shipped).
name: train_ablation
description: learned policy per planner setting (no-model planner variants)
split: val_seen
max_actions: 15
defaults:
  perceiver: roasp-clip-labels
  demo_selector: tfidf
  policy: {name: learned, params: {epochs: 4, teacher_epochs: 3}}
  seed: 0
matrix:
  planner: [[hli], [hli, gosp-prior], [hli, gosp-prior, sodp-retrieval]]
