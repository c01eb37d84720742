mic_test(test_lm_cache test_lm_cache.cpp LIBS mic_lm_cache)
mic_test(test_gpt2_tokenizer test_gpt2_tokenizer.cpp LIBS mic_plugin_support)
