if(MIC_WITH_TORCH)
  mic_test(test_sentence_embedding test_sentence_embedding.cpp LIBS mic_plugin_registry mic::formats
           ${TORCH_LIBRARIES})
  add_dependencies(test_sentence_embedding mic_demo_selector_sentence_embedding)
endif()
