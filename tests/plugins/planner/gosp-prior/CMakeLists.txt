mic_test(test_gosp_prior test_gosp_prior.cpp LIBS mic_plugin_registry mic::text nlohmann_json::nlohmann_json)
add_dependencies(test_gosp_prior mic_planner_gosp_prior)
