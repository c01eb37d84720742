# core/lm: the shared SQLite response cache.
mic_test(test_lm_cache test_lm_cache.cpp LIBS mic_lm_cache)
