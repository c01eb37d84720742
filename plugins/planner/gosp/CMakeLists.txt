mic_plugin(gosp.cpp LIBS mic_plugin_support)
