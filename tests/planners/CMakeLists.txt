mic_test(test_planners test_gosp.cpp test_sodp.cpp test_gosp_prior.cpp
         LIBS mic_plugin_registry nlohmann_json::nlohmann_json)
add_dependencies(test_planners mic_planner_gosp mic_planner_sodp mic_planner_gosp_prior mic_planner_sodp_retrieval)
