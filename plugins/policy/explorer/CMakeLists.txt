mic_plugin(explorer.cpp LIBS mic_plugin_support)
