#!/usr/bin/python3
"""PyTorch eager timings of GPT-2 on a checkpoint folder, for bench/gpt2.

Same weights, prompt length and new tokens as the C++ driver; the model is
scripts/gpt2_reference.py (written like Hugging Face's GPT2LMHeadModel: the
past keys/values are concatenated each step). Prints one JSON object.

    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 /usr/bin/python3 bench/gpt2/torch_eager.py \
        --model-dir /tmp/mic_gpt2_bench_124m --batch 1 --prompt-tokens 200 --new-tokens 20
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
import torch  # noqa: E402

from gpt2_reference import GPT2  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--model-dir", required=True)
    ap.add_argument("--batch", type=int, default=1)
    ap.add_argument("--prompt-tokens", type=int, default=200)
    ap.add_argument("--new-tokens", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    model = GPT2(a.model_dir)
    vocab = model.cfg["vocab_size"]
    g = torch.Generator().manual_seed(0)
    ids = torch.randint(0, vocab, (a.batch, a.prompt_tokens), generator=g)
    best_prefill, best_prefill_full, best_decode = float("inf"), float("inf"), float("inf")
    with torch.inference_mode():
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            logits, past = model.forward(ids)  # logits at every position, as GPT2LMHeadModel
            t1 = time.perf_counter()
            best_prefill_full = min(best_prefill_full, t1 - t0)
            t0 = time.perf_counter()
            logits, past = model.forward(ids, last_only=True)
            t1 = time.perf_counter()
            best_prefill = min(best_prefill, t1 - t0)
            nxt = logits[:, -1].argmax(-1, keepdim=True)
            t0 = time.perf_counter()
            for _ in range(a.new_tokens):
                logits, past = model.forward(nxt, past, last_only=True)
                nxt = logits[:, -1].argmax(-1, keepdim=True)
            best_decode = min(best_decode, time.perf_counter() - t0)
    print(json.dumps({"batch": a.batch, "prefill_s": best_prefill, "prefill_full_logits_s": best_prefill_full,
                      "decode_s": best_decode, "decode_tok_s": a.batch * a.new_tokens / best_decode,
                      "torch": torch.__version__, "threads": torch.get_num_threads()}))


if __name__ == "__main__":
    main()
