# sodp (dynamic, static, chained after gosp) and sodp-retrieval.
mic_test(test_sodp test_sodp.cpp LIBS mic_plugin_registry mic::text nlohmann_json::nlohmann_json)
add_dependencies(test_sodp mic_planner_gosp mic_planner_sodp mic_planner_sodp_retrieval)
