# DUET's model port: parity with DUET's outputs (fixtures/, made by
# scripts/duet_parity.py), weights round trip and refused files, config errors.
mic_test(test_duet_model test_duet_model.cpp $<TARGET_OBJECTS:mic_duet_model>
         LIBS mic::base mic::formats ${TORCH_LIBRARIES})
target_include_directories(test_duet_model PRIVATE ${PROJECT_SOURCE_DIR}/plugins/policy/duet)
target_compile_definitions(test_duet_model PRIVATE MIC_DUET_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
# The agent's geometry and graph map on hand-built cases.
mic_test(test_duet_geometry test_duet_geometry.cpp $<TARGET_OBJECTS:mic_duet_agent> $<TARGET_OBJECTS:mic_duet_model>
         LIBS mic::base mic::formats mic::features ${TORCH_LIBRARIES})
target_include_directories(test_duet_geometry PRIVATE ${PROJECT_SOURCE_DIR}/plugins/policy/duet)
# Whole episodes through the plugin and the rollout, on a hand-built scan with
# feature files, a config and random weights the test writes.
mic_test(test_duet_agent test_duet_agent.cpp $<TARGET_OBJECTS:mic_duet_agent> $<TARGET_OBJECTS:mic_duet_model>
         LIBS mic_training mic_plugin_registry mic::base mic::formats mic::features ${TORCH_LIBRARIES})
target_include_directories(test_duet_agent PRIVATE ${PROJECT_SOURCE_DIR}/plugins/policy/duet)
add_dependencies(test_duet_agent mic_policy_duet)
# Fine-tuning through the plugin on learned's grid houses with generated DUET files.
mic_test(test_duet_training test_duet_training.cpp LIBS mic_training mic_plugin_registry mic::features)
target_include_directories(test_duet_training PRIVATE ${PROJECT_SOURCE_DIR}/tests/plugins/policy/learned)
add_dependencies(test_duet_training mic_policy_duet mic_planner_hli)
