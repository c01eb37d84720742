mic_plugin(torchscript.cpp TORCH LIBS mic::base mic::navigation mic::text mic::tokenizers)
