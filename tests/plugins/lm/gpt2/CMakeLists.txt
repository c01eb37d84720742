# plugins/lm/gpt2: the libtorch model against an independent PyTorch reference, and the plugin.
if(MIC_WITH_TORCH)
  mic_test(test_gpt2_model test_gpt2_model.cpp ${PROJECT_SOURCE_DIR}/plugins/lm/gpt2/gpt2_model.cpp
           LIBS mic::formats ${TORCH_LIBRARIES})
  target_include_directories(test_gpt2_model PRIVATE ${PROJECT_SOURCE_DIR}/plugins/lm/gpt2)
  mic_test(test_gpt2_plugin test_gpt2_plugin.cpp LIBS mic_plugin_registry mic::tokenizers mic::formats)
  add_dependencies(test_gpt2_plugin mic_lm_gpt2)
endif()
