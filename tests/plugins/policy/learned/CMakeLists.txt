mic_test(test_learned test_learned.cpp LIBS mic_training mic_plugin_registry)
add_dependencies(test_learned mic_policy_learned mic_planner_hli)
# Quality: trained vs untrained vs a random walk, through the public plugin only.
mic_test(test_learned_quality test_learned_quality.cpp LIBS mic_training mic_plugin_registry)
add_dependencies(test_learned_quality mic_policy_learned mic_planner_hli mic_policy_random)
