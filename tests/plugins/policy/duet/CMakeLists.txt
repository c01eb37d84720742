# The agent's geometry and graph map (no plugin needed).
mic_test(test_duet_geometry test_duet_geometry.cpp ${PROJECT_SOURCE_DIR}/plugins/policy/duet/geometry.cpp
         ${PROJECT_SOURCE_DIR}/plugins/policy/duet/graph_map.cpp LIBS mic::base ${TORCH_LIBRARIES})
target_include_directories(test_duet_geometry PRIVATE ${PROJECT_SOURCE_DIR}/plugins/policy/duet)
# Fine-tuning through the plugin on learned's grid houses with generated DUET files.
mic_test(test_duet_training test_duet_training.cpp LIBS mic_training mic_plugin_registry mic::features)
target_include_directories(test_duet_training PRIVATE ${PROJECT_SOURCE_DIR}/tests/plugins/policy/learned)
add_dependencies(test_duet_training mic_policy_duet mic_planner_hli)
