#!/usr/bin/python3
"""Reference GPT-2 token ids for tests/libs/tokenizers/test_gpt2_bpe.cpp.

An independent pure-Python GPT-2 byte-level BPE: the pre-tokenizer is GPT-2's
own regex, run by Python's `re` with \\p{L} and \\p{N} expanded from
`unicodedata` (Python's `re` has no \\p{..}); the merge loop follows
openai/gpt-2 src/encoder.py. Writes tests/libs/tokenizers/fixtures/gpt2_bpe_cases.json.

    /usr/bin/python3 scripts/gpt2_bpe_reference.py ../shared/data/tokenizers/gpt2
"""
import json
import os
import re
import sys
import unicodedata


def char_class(pred):
    ranges, start, prev = [], None, None
    for cp in range(sys.maxunicode + 1):
        if pred(chr(cp)):
            if start is None:
                start = cp
            prev = cp
        elif start is not None:
            ranges.append((start, prev))
            start = None
    if start is not None:
        ranges.append((start, prev))
    return "".join(re.escape(chr(a)) if a == b else re.escape(chr(a)) + "-" + re.escape(chr(b)) for a, b in ranges)


L = char_class(lambda c: unicodedata.category(c).startswith("L"))
N = char_class(lambda c: unicodedata.category(c).startswith("N"))
PAT = re.compile(r"""'s|'t|'re|'ve|'m|'ll|'d| ?[%s]+| ?[%s]+| ?[^\s%s%s]+|\s+(?!\S)|\s+""" % (L, N, L, N))


def bytes_to_unicode():
    bs = list(range(ord("!"), ord("~") + 1)) + list(range(ord("¡"), ord("¬") + 1)) + list(range(ord("®"), ord("ÿ") + 1))
    cs = bs[:]
    n = 0
    for b in range(256):
        if b not in bs:
            bs.append(b)
            cs.append(256 + n)
            n += 1
    return dict(zip(bs, map(chr, cs)))


class Encoder:
    def __init__(self, folder):
        with open(os.path.join(folder, "encoder.json"), encoding="utf-8") as f:
            self.encoder = json.load(f)
        with open(os.path.join(folder, "vocab.bpe"), encoding="utf-8") as f:
            merges = [tuple(l.split()) for l in f.read().split("\n")[1:] if l.strip()]
        self.ranks = {m: i for i, m in enumerate(merges)}
        self.byte_encoder = bytes_to_unicode()

    def bpe(self, token):
        word = list(token)
        while len(word) > 1:
            pairs = {(word[i], word[i + 1]) for i in range(len(word) - 1)}
            best = min(pairs, key=lambda p: self.ranks.get(p, float("inf")))
            if best not in self.ranks:
                break
            out, i = [], 0
            while i < len(word):
                if i + 1 < len(word) and (word[i], word[i + 1]) == best:
                    out.append(word[i] + word[i + 1])
                    i += 2
                else:
                    out.append(word[i])
                    i += 1
            word = out
        return word

    def encode(self, text):
        ids = []
        for piece in PAT.findall(text):
            token = "".join(self.byte_encoder[b] for b in piece.encode("utf-8"))
            ids.extend(self.encoder[t] for t in self.bpe(token))
        return ids


CASES = [
    "Hello world",
    " Hello",
    "",
    "Empty the washing machine on level one",
    "Go to the kitchen and pick up the mug on the counter.",
    "Goal: The target object is a washing machine. It is usually in a laundry room",
    "Step 1: Walk past the sofa.\nStep 2: Turn left at the stairs.\n",
    "I'm sure you'll see it's the 2nd door; they've said we'd go.",
    "She said 'hello' and LEFT",
    "numbers 12345 and 3.14159, 1,000,000 and -42",
    "multiple   spaces  here   ",
    "tabs\tand\nnewlines\n\n\nend",
    "   leading spaces",
    "trailing newline\n",
    "punctuation!!! ??? ... --- (brackets) [square] {curly} <angle>",
    "emails: someone@example.com, urls: https://example.com/a?b=c&d=e",
    "café naïve résumé Zürich façade",
    "Ελληνικά κείμενα και русский текст",
    "日本語のテキストと中文文本",
    "emoji 🙂 and 🏠🚪 symbols",
    "mixed: über-cool 1st 2nd 3rd 100%",
    "ALL CAPS SHOUTING AND lowercase whispering",
    "bedroom#1 living_room dining-room",
    "\u00a0non-breaking\u00a0space",
    "a" * 40,
    "supercalifragilisticexpialidocious antidisestablishmentarianism",
]


def main():
    folder = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data",
                                                                 "tokenizers", "gpt2")
    enc = Encoder(folder)
    assert enc.encode("Hello world") == [15496, 995], "reference broken"
    assert enc.encode(" Hello") == [18435], "reference broken"
    cases = [{"text": t, "ids": enc.encode(t), "pieces": PAT.findall(t)} for t in CASES]
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "libs", "tokenizers", "fixtures", "gpt2_bpe_cases.json")
    with open(out, "w", encoding="utf-8") as f:
        f.write('{"generated_by": "scripts/gpt2_bpe_reference.py", "cases": [\n')
        f.write(",\n".join(json.dumps(c, ensure_ascii=False) for c in cases))
        f.write("\n]}\n")
    print("wrote", len(cases), "cases to", os.path.normpath(out))


if __name__ == "__main__":
    main()
