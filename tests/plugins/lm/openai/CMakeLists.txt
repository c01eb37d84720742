mic_test(test_openai test_openai.cpp LIBS mic_plugin_registry nlohmann_json::nlohmann_json Threads::Threads)
add_dependencies(test_openai mic_lm_openai)
