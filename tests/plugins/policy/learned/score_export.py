"""score_export.py MODULE BATCH EXPECTED: loads a mic-learned-export module
with Python's torch, runs it on a batch saved by the C++ test and compares its
scores with the C++ model's (exit 1 with the largest difference otherwise)."""
import sys

import torch

module = torch.jit.load(sys.argv[1])
batch = torch.load(sys.argv[2])
expected = torch.load(sys.argv[3])
assert module.mic_contract == "mic-learned-graph/1", module.mic_contract
assert len(module.vocabulary) > 0
with torch.no_grad():
    scores = module(batch)
failed = False
for name, got, want in zip(("actions", "objects", "progress"), scores, expected):
    inf = want.isinf()
    same_inf = torch.equal(inf, got.isinf())
    close = torch.allclose(got.masked_fill(inf, 0), want.masked_fill(inf, 0), rtol=1e-5, atol=1e-6)
    if not (same_inf and close):
        print(f"{name}: -inf where expected {same_inf}, largest difference "
              f"{(got.masked_fill(inf, 0) - want.masked_fill(inf, 0)).abs().max().item()}")
        failed = True
print("python scores", "differ" if failed else "agree", "on", batch["text_row"].numel(), "decisions")
sys.exit(1 if failed else 0)
