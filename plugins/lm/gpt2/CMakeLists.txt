mic_plugin(gpt2.cpp TORCH SOURCES gpt2_model.cpp LIBS mic::base mic::formats mic::tokenizers mic::torch_device)
