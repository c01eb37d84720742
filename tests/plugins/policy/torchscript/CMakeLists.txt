if(MIC_WITH_TORCH)
  mic_test(test_torchscript_policy test_torchscript_policy.cpp LIBS mic_plugin_registry ${TORCH_LIBRARIES})
  add_dependencies(test_torchscript_policy mic_policy_torchscript)
endif()
