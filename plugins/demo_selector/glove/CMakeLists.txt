mic_plugin(glove.cpp LIBS mic_plugin_support)
