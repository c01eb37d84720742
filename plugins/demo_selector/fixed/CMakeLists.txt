mic_plugin(fixed.cpp LIBS mic_plugin_support)
