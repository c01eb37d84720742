mic_test(test_replay test_replay.cpp LIBS mic_plugin_registry)
add_dependencies(test_replay mic_lm_replay)
