# Policies: the navigation helpers, and random, oracle and explorer loaded
# through the registry and run in the real Environment.
mic_test(test_policy_helpers test_policy_helpers.cpp LIBS mic::navigation mic::reverie)
mic_test(test_policies test_policies.cpp LIBS mic_runner mic_world mic_plugin_registry)
add_dependencies(test_policies mic_policy_random mic_policy_oracle mic_policy_explorer)
if(MIC_WITH_TORCH)
  mic_test(test_torchscript_policy test_torchscript_policy.cpp LIBS mic_plugin_registry ${TORCH_LIBRARIES})
  add_dependencies(test_torchscript_policy mic_policy_torchscript)
endif()
