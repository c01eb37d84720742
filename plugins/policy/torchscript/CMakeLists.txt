mic_plugin(torchscript.cpp TORCH LIBS mic_plugin_support)
