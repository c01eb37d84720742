mic_test(test_perception_support test_support.cpp LIBS mic::base mic::formats mic::tokenizers mic::reverie)
mic_test(test_perceivers test_perceivers.cpp LIBS mic_plugin_registry mic::formats)
add_dependencies(test_perceivers mic_perceiver_none mic_perceiver_roasp_clip_labels mic_perceiver_annotations
                 mic_perceiver_roasp_clip)
mic_test(test_selectors test_selectors.cpp LIBS mic_plugin_registry mic::formats)
add_dependencies(test_selectors mic_demo_selector_tfidf mic_demo_selector_glove mic_demo_selector_fixed
                 mic_demo_selector_random)
if(MIC_WITH_TORCH)
  mic_test(test_sentence_embedding test_sentence_embedding.cpp LIBS mic_plugin_registry mic::formats
           ${TORCH_LIBRARIES})
  add_dependencies(test_sentence_embedding mic_demo_selector_sentence_embedding)
endif()
