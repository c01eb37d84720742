mic_plugin(random.cpp LIBS mic_plugin_support)
