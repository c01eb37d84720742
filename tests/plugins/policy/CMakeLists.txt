# random, oracle and explorer loaded through the registry and run through the
# core's episode stepper; a probe policy that reports what its context granted,
# built beside the test (never into the real plugin folder).
add_library(fixture_policy_names_probe MODULE fixtures/names_probe.cpp)
target_link_libraries(fixture_policy_names_probe PRIVATE mic_interfaces)
target_compile_options(fixture_policy_names_probe PRIVATE ${MIC_WARNINGS})
set_target_properties(fixture_policy_names_probe PROPERTIES PREFIX "" OUTPUT_NAME mic_policy_fixture_names_probe
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
mic_test(test_policies test_policies.cpp LIBS mic_runner mic_world mic_plugin_registry)
target_compile_definitions(test_policies PRIVATE MIC_POLICY_FIXTURE_DIR="${CMAKE_CURRENT_BINARY_DIR}/fixtures")
add_dependencies(test_policies mic_policy_random mic_policy_oracle mic_policy_explorer mic_perceiver_annotations
                 fixture_policy_names_probe)
