"""Reading and writing safetensors files with torch alone (Debian has no
`safetensors` package): 8-byte little-endian header length, JSON header
{name: {dtype, shape, data_offsets}}, then the raw little-endian data."""
import json
import struct

import torch

_DTYPES = {torch.float32: "F32", torch.int64: "I64", torch.int32: "I32", torch.bool: "BOOL",
           torch.float16: "F16", torch.bfloat16: "BF16", torch.float64: "F64"}
_TORCH = {v: k for k, v in _DTYPES.items()}


def write(path, tensors, metadata=None):
    """tensors: {name: torch.Tensor}, written in the given order."""
    header, blobs, offset = {}, [], 0
    if metadata:
        header["__metadata__"] = {str(k): str(v) for k, v in metadata.items()}
    for name, t in tensors.items():
        t = t.detach().cpu().contiguous()
        if t.dtype not in _DTYPES:
            raise ValueError(f"{path}: {name}: cannot write dtype {t.dtype}")
        data = t.reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b""
        header[name] = {"dtype": _DTYPES[t.dtype], "shape": list(t.shape),
                        "data_offsets": [offset, offset + len(data)]}
        blobs.append(data)
        offset += len(data)
    text = json.dumps(header).encode()
    text += b" " * ((8 - len(text) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)))
        f.write(text)
        for b in blobs:
            f.write(b)


def read(path):
    """{name: torch.Tensor} of every tensor of the file."""
    with open(path, "rb") as f:
        raw = f.read()
    (n,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8:8 + n])
    header.pop("__metadata__", None)
    out = {}
    for name, h in header.items():
        begin, end = h["data_offsets"]
        data = bytearray(raw[8 + n + begin:8 + n + end])
        dtype = _TORCH[h["dtype"]]
        t = torch.frombuffer(data, dtype=torch.uint8) if data else torch.empty(0, dtype=torch.uint8)
        out[name] = t.view(dtype).reshape(h["shape"]).clone()
    return out
