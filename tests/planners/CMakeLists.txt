mic_test(test_planners test_gosp.cpp test_sodp.cpp test_gosp_prior.cpp
         LIBS mic_plugin_registry mic::text nlohmann_json::nlohmann_json)
add_dependencies(test_planners mic_planner_gosp mic_planner_sodp mic_planner_gosp_prior mic_planner_sodp_retrieval)

# With a real selector over the real demonstration set (built only where the
# tfidf selector plugin is part of the tree).
if(TARGET mic_demo_selector_tfidf)
  mic_test(test_planners_real test_planners_real.cpp LIBS mic_plugin_registry nlohmann_json::nlohmann_json)
  add_dependencies(test_planners_real mic_planner_sodp mic_planner_sodp_retrieval mic_demo_selector_tfidf)
endif()
