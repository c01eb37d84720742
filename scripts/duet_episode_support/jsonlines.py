"""Stand-in, written for mic, for the `jsonlines` package that DUET's
utils/data.py and reverie/data_utils.py import; the episode parity run reads
no JSON-lines file."""
