# Paper Table 3: the baseline against static and dynamic planning. Static:
# SODP asks the model once for the whole step list; dynamic: SODP re-plans
# the next step whenever the perceived room changes (the full MiC model,
# HLI+GOSP+SODP, as the last row of Table 2). Needs GPT-2 weights, as
# paper_table2.yaml (or --lm '{name: gpt2, params: {model_dir: ...}}');
# paper_table3_offline.yaml runs without a model.
name: paper_table3
split: val_seen
max_actions: 15
defaults:
  perceiver: roasp-clip-labels
  demo_selector: tfidf
  policy: explorer
  lm: {name: gpt2, params: {model_dir: models/gpt2-xl}}
  seed: 0
include:
  - {name: baseline, planner: [hli]}
  - {name: static, planner: [hli, gosp, {name: sodp, params: {mode: static}}]}
  - {name: dynamic, planner: [hli, gosp, {name: sodp, params: {mode: dynamic}}]}
