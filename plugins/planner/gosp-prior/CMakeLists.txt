mic_plugin(gosp_prior.cpp LIBS mic_plugin_support)
