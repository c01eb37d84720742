"""Stand-in, written for mic, for the `line_profiler` package that DUET's
reverie/agent_obj.py imports and never uses at run time."""
