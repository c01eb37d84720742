mic_plugin(sodp.cpp LIBS mic_plugin_support)
