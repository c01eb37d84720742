# libs/learned_inputs: the learned policy's target cues and features, and how
# its scores become actions (the stop rule).
if(MIC_WITH_TORCH)
  mic_test(test_learned_features test_features.cpp LIBS mic::learned_inputs)
  mic_test(test_learned_decider test_decider.cpp LIBS mic::learned_inputs)
endif()
