# core/stats and the comparisons built on it (runner/comparison): exact small
# cases here; the comparison against scipy is tests/core/stats/python (pytest).
mic_test(test_stats test_stats.cpp LIBS mic_stats)
mic_test(test_comparison test_comparison.cpp LIBS mic_runner)
