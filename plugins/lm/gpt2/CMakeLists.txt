mic_plugin(gpt2.cpp TORCH SOURCES gpt2_model.cpp LIBS mic_plugin_support)
