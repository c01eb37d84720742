mic_plugin(annotations.cpp LIBS mic_plugin_support)
