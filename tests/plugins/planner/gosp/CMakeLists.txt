mic_test(test_gosp test_gosp.cpp LIBS mic_plugin_registry mic::text nlohmann_json::nlohmann_json)
add_dependencies(test_gosp mic_planner_gosp)
