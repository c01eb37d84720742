mic_plugin(torchscript.cpp TORCH LIBS mic::base mic::navigation mic::reverie mic::text mic::tokenizers)
