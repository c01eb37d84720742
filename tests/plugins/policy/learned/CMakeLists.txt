mic_test(test_learned test_learned.cpp LIBS mic_training mic_plugin_registry mic::features)
add_dependencies(test_learned mic_policy_learned mic_planner_hli)
# Quality: trained vs untrained vs a random walk, through the public plugin only.
mic_test(test_learned_quality test_learned_quality.cpp LIBS mic_training mic_plugin_registry)
add_dependencies(test_learned_quality mic_policy_learned mic_planner_hli mic_policy_random)
# The policy's input features, compiled in (they need no libtorch).
mic_test(test_learned_features test_features.cpp ${PROJECT_SOURCE_DIR}/plugins/policy/learned/features.cpp
         LIBS mic::features mic::navigation mic::reverie mic::text mic::base)
target_include_directories(test_learned_features PRIVATE ${PROJECT_SOURCE_DIR}/plugins/policy/learned)
# How scores become actions (decider.cpp needs no libtorch either).
mic_test(test_learned_decider test_decider.cpp ${PROJECT_SOURCE_DIR}/plugins/policy/learned/decider.cpp
         ${PROJECT_SOURCE_DIR}/plugins/policy/learned/features.cpp
         LIBS mic::features mic::navigation mic::reverie mic::text mic::base)
target_include_directories(test_learned_decider PRIVATE ${PROJECT_SOURCE_DIR}/plugins/policy/learned)
