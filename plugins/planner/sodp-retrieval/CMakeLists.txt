mic_plugin(sodp_retrieval.cpp LIBS mic_plugin_support)
