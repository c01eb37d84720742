mic_plugin(roasp_clip.cpp LIBS mic_plugin_support)
