#!/usr/bin/env python3
"""Exports a Sentence-BERT model as the TorchScript encoder that mic's
`sentence-embedding` demonstration selector loads.

The exported module's contract (what the C++ plugin calls):

    forward(input_ids: Long[B, T], attention_mask: Long[B, T]) -> Float[B, D]

one embedding per sentence, pooled inside the module as the Sentence-BERT
model pools (mean over the tokens whose mask is 1, or the [CLS] token), then
L2-normalised if the model normalises. The inputs are BERT WordPiece ids:
[CLS] tokens [SEP], padded with [PAD]. The plugin tokenises in C++ from the
vocab.txt written beside the model, so only WordPiece (BERT-family) models
are supported; the script refuses others.

Usage (needs sentence-transformers, run where the model can be loaded):

    python3 scripts/export_sentence_encoder.py sentence-transformers/all-MiniLM-L6-v2 models/minilm
    # writes models/minilm/encoder.pt, models/minilm/vocab.txt, models/minilm/encoder.json

and prints the selector parameters to put in a config. The export is checked:
the traced module's embeddings are compared with SentenceTransformer.encode().

    python3 scripts/export_sentence_encoder.py --stand-in OUT_DIR [--dim 384]

writes a small random stand-in encoder (an embedding table with a linear
layer, same contract, a made-up vocabulary) with plain PyTorch, for trying
the plugin or timing it where no Sentence-BERT weights exist. Its picks mean
nothing.
"""
import argparse
import json
import os
import sys

import torch


class SentenceEncoder(torch.nn.Module):
    """A token encoder (returning hidden states [B, T, H] first) plus pooling."""

    def __init__(self, transformer, pooling="mean", normalize=False):
        super().__init__()
        if pooling not in ("mean", "cls", "max"):
            raise ValueError(f"pooling '{pooling}': expected mean, cls or max")
        self.transformer = transformer
        self.pooling = pooling
        self.normalize = normalize

    def forward(self, input_ids, attention_mask):
        hidden = self.transformer(input_ids=input_ids, attention_mask=attention_mask)[0]
        mask = attention_mask.unsqueeze(-1).to(hidden.dtype)
        if self.pooling == "cls":
            out = hidden[:, 0]
        elif self.pooling == "max":
            out = (hidden - (1.0 - mask) * 1e9).max(dim=1)[0]
        else:
            out = (hidden * mask).sum(1) / mask.sum(1).clamp(min=1e-9)
        if self.normalize:
            out = torch.nn.functional.normalize(out, p=2.0, dim=1)
        return out


class StandInTransformer(torch.nn.Module):
    """Embedding + linear + tanh: the shape of a transformer's output, no more."""

    def __init__(self, vocab_size, dim):
        super().__init__()
        self.embed = torch.nn.Embedding(vocab_size, dim)
        self.proj = torch.nn.Linear(dim, dim)

    def forward(self, input_ids, attention_mask):
        return (torch.tanh(self.proj(self.embed(input_ids))),)


def write_outputs(out_dir, module, example, vocab_tokens, meta):
    os.makedirs(out_dir, exist_ok=True)
    module.eval()
    with torch.no_grad():
        traced = torch.jit.trace(module, example, check_trace=False)
    model_path = os.path.join(out_dir, "encoder.pt")
    traced.save(model_path)
    if vocab_tokens is not None:
        with open(os.path.join(out_dir, "vocab.txt"), "w", encoding="utf-8") as f:
            for t in vocab_tokens:
                f.write(t + "\n")
    with open(os.path.join(out_dir, "encoder.json"), "w", encoding="utf-8") as f:
        json.dump(meta, f, indent=2)
    return traced, model_path


def print_params(model_path, meta):
    print("selector parameters:")
    print("  name: sentence-embedding")
    print(f"  params: {{model: {model_path}, lower_case: {str(meta['lower_case']).lower()}, "
          f"max_length: {meta['max_length']}}}")


def export_stand_in(out_dir, dim):
    words = ("exit the bedroom turn left right into kitchen go up down stairs stop at top walk "
             "fridge by enter bathroom sink wait hallway door living room table chair bed").split()
    vocab = ["[PAD]", "[UNK]", "[CLS]", "[SEP]", "[MASK]"] + words + [",", "."]
    torch.manual_seed(0)
    module = SentenceEncoder(StandInTransformer(len(vocab), dim), "mean")
    example = (torch.tensor([[2, 5, 6, 3], [2, 7, 3, 0]]), torch.tensor([[1, 1, 1, 1], [1, 1, 1, 0]]))
    meta = {"model": "stand-in (random)", "dim": dim, "pooling": "mean", "normalize": False,
            "lower_case": True, "max_length": 128}
    _, model_path = write_outputs(out_dir, module, example, vocab, meta)
    print(f"wrote a random stand-in encoder to {model_path} (dim {dim}, {len(vocab)} tokens)")
    print_params(model_path, meta)


def export_sentence_transformer(name, out_dir):
    try:
        from sentence_transformers import SentenceTransformer
    except ImportError:
        sys.exit("sentence-transformers is not installed (pip install sentence-transformers)")
    st = SentenceTransformer(name, device="cpu")
    first = st[0]
    tokenizer = first.tokenizer
    vocab = getattr(tokenizer, "vocab", None)
    if not vocab or "[CLS]" not in vocab or "[SEP]" not in vocab:
        sys.exit(f"{name}: not a WordPiece (BERT-family) tokenizer; the C++ selector tokenises with vocab.txt only")
    pooling, normalize = "mean", False
    for module in st:
        kind = type(module).__name__
        if kind == "Pooling":
            mode = module.get_pooling_mode_str()
            pooling = {"mean": "mean", "cls": "cls", "max": "max"}.get(mode)
            if pooling is None:
                sys.exit(f"{name}: pooling '{mode}' is not supported (mean, cls, max)")
        elif kind == "Normalize":
            normalize = True
    transformer = first.auto_model
    transformer.config.return_dict = False
    encoder = SentenceEncoder(transformer, pooling, normalize)
    sentences = ["Go to the kitchen and wipe the counter.", "Exit the bedroom, turn left and stop at the stairs."]
    batch = tokenizer(sentences, padding=True, return_tensors="pt")
    example = (batch["input_ids"], batch["attention_mask"])
    ordered = sorted(vocab.items(), key=lambda kv: kv[1])
    if [i for _, i in ordered] != list(range(len(ordered))):
        sys.exit(f"{name}: vocabulary ids are not contiguous from 0")
    meta = {"model": name, "dim": st.get_sentence_embedding_dimension(), "pooling": pooling,
            "normalize": normalize, "lower_case": bool(getattr(tokenizer, "do_lower_case", True)),
            "max_length": int(st.max_seq_length)}
    traced, model_path = write_outputs(out_dir, encoder, example, [t for t, _ in ordered], meta)
    with torch.no_grad():
        ours = traced(*example)
    ref = torch.tensor(st.encode(sentences, convert_to_numpy=True))
    diff = (ours - ref).abs().max().item()
    print(f"exported {name} to {model_path}: dim {meta['dim']}, pooling {pooling}, "
          f"normalize {normalize}; max |traced - encode()| = {diff:.2e}")
    if diff > 1e-4:
        sys.exit("the traced module disagrees with SentenceTransformer.encode(); not exporting a wrong model")
    print_params(model_path, meta)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model", nargs="?", help="a Sentence-BERT model name or folder")
    ap.add_argument("out_dir", help="folder for encoder.pt, vocab.txt and encoder.json")
    ap.add_argument("--stand-in", action="store_true", help="write a random stand-in encoder instead")
    ap.add_argument("--dim", type=int, default=384, help="stand-in embedding size")
    args = ap.parse_args()
    if args.stand_in:
        export_stand_in(args.out_dir, args.dim)
    elif args.model:
        export_sentence_transformer(args.model, args.out_dir)
    else:
        ap.error("give a model (or --stand-in)")


if __name__ == "__main__":
    main()
