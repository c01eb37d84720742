"""Support code for mic's DUET scripts (duet_checkpoint.py, duet_parity.py, bench/bench_duet.py)."""
