# sodp and sodp-retrieval with the tfidf selector on the real demonstration set.
mic_test(test_planners_real test_planners_real.cpp LIBS mic_plugin_registry nlohmann_json::nlohmann_json)
add_dependencies(test_planners_real mic_planner_sodp mic_planner_sodp_retrieval mic_demo_selector_tfidf)
