#!/usr/bin/python3
"""An independent PyTorch eager GPT-2 (written like Hugging Face's GPT2LMHeadModel),
reading the same checkpoint folder as mic's gpt2 plugin: config.json +
model.safetensors (parsed here with json + numpy; no safetensors package).

Used by tests/plugins/lm/gpt2/test_gpt2_model.cpp (reference logits) and bench/gpt2
(PyTorch eager timings). Needs Debian's python3-torch: run with /usr/bin/python3.

    /usr/bin/python3 scripts/gpt2_reference.py MODEL_DIR IDS_JSON OUT_JSON
IDS_JSON is [[id, ...], ...] (one unpadded sequence per row); OUT_JSON gets
{"logits": [row][position][vocab]}.
"""
import json
import math
import os
import struct
import sys

import numpy as np

try:
    import torch
    import torch.nn.functional as F
except ImportError:  # the C++ test skips on this status (Debian's python3-torch is missing)
    print("gpt2_reference.py: cannot import torch; install python3-torch and run with /usr/bin/python3",
          file=sys.stderr)
    sys.exit(77)


def load_safetensors(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8:8 + n])
    base = 8 + n
    out = {}
    for name, info in header.items():
        if name == "__metadata__":
            continue
        a, b = info["data_offsets"]
        raw = data[base + a:base + b]
        dtype = info["dtype"]
        if dtype == "F32":
            arr = np.frombuffer(raw, dtype="<f4")
        elif dtype == "F16":
            arr = np.frombuffer(raw, dtype="<f2").astype(np.float32)
        elif dtype == "BF16":
            arr = (np.frombuffer(raw, dtype="<u2").astype(np.uint32) << 16).view(np.float32)
        else:
            raise ValueError(f"{path}: {name}: unsupported dtype {dtype}")
        out[name[len("transformer."):] if name.startswith("transformer.") else name] = torch.from_numpy(
            arr.copy()).reshape(info["shape"])
    return out


def gelu_new(x):
    return 0.5 * x * (1.0 + torch.tanh(math.sqrt(2.0 / math.pi) * (x + 0.044715 * torch.pow(x, 3.0))))


class GPT2:
    def __init__(self, folder):
        with open(os.path.join(folder, "config.json")) as f:
            self.cfg = json.load(f)
        self.w = load_safetensors(os.path.join(folder, "model.safetensors"))
        self.eps = self.cfg.get("layer_norm_epsilon", 1e-5)

    def forward(self, ids, past=None, attention_mask=None, position_ids=None, last_only=False):
        """ids [B, T]; past: list of (k, v) per layer; attention_mask [B, past+T] (1 = token).
        Returns logits [B, T, V] ([B, 1, V] when last_only) and the new past
        (concatenated, as Hugging Face does)."""
        w, H = self.w, self.cfg["n_head"]
        B, T = ids.shape
        P = 0 if past is None else past[0][0].shape[2]
        if position_ids is None:
            position_ids = torch.arange(P, P + T).unsqueeze(0).expand(B, T)
        x = w["wte.weight"][ids] + w["wpe.weight"][position_ids]
        E = x.shape[-1]
        D = E // H
        causal = torch.tril(torch.ones(P + T, P + T, dtype=torch.bool))[P:P + T]
        allowed = causal.unsqueeze(0).unsqueeze(0)
        if attention_mask is not None:
            allowed = allowed & attention_mask.bool()[:, None, None, :]
        new_past = []
        for i in range(self.cfg["n_layer"]):
            p = f"h.{i}."
            h = F.layer_norm(x, (E,), w[p + "ln_1.weight"], w[p + "ln_1.bias"], self.eps)
            qkv = torch.addmm(w[p + "attn.c_attn.bias"], h.reshape(-1, E), w[p + "attn.c_attn.weight"]).view(B, T, 3 * E)
            q, k, v = qkv.split(E, dim=2)
            q, k, v = (t.view(B, T, H, D).transpose(1, 2) for t in (q, k, v))
            if past is not None:
                k = torch.cat([past[i][0], k], dim=2)
                v = torch.cat([past[i][1], v], dim=2)
            new_past.append((k, v))
            att = torch.matmul(q, k.transpose(-1, -2)) / math.sqrt(D)
            att = att.masked_fill(~allowed, torch.finfo(att.dtype).min)
            y = torch.matmul(att.softmax(-1), v).transpose(1, 2).reshape(-1, E)
            x = x + torch.addmm(w[p + "attn.c_proj.bias"], y, w[p + "attn.c_proj.weight"]).view(B, T, E)
            h = F.layer_norm(x, (E,), w[p + "ln_2.weight"], w[p + "ln_2.bias"], self.eps)
            m = gelu_new(torch.addmm(w[p + "mlp.c_fc.bias"], h.reshape(-1, E), w[p + "mlp.c_fc.weight"]))
            x = x + torch.addmm(w[p + "mlp.c_proj.bias"], m, w[p + "mlp.c_proj.weight"]).view(B, T, E)
        if last_only:
            x = x[:, -1:]
        x = F.layer_norm(x, (E,), w["ln_f.weight"], w["ln_f.bias"], self.eps)
        return torch.matmul(x, w["wte.weight"].t()), new_past


def main():
    folder, ids_file, out_file = sys.argv[1:4]
    torch.set_num_threads(1)
    model = GPT2(folder)
    with open(ids_file) as f:
        rows = json.load(f)
    with torch.no_grad():
        logits = [model.forward(torch.tensor([r], dtype=torch.long))[0][0].tolist() for r in rows]
    with open(out_file, "w") as f:
        json.dump({"logits": logits}, f)


if __name__ == "__main__":
    main()
