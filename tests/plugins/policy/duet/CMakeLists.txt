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
