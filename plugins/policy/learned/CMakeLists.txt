mic_plugin(learned.cpp TORCH SOURCES features.cpp model.cpp agent.cpp LIBS mic_plugin_support)
