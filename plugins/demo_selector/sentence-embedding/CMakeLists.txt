mic_plugin(sentence_embedding.cpp TORCH LIBS mic::base mic::formats mic::reverie mic::tokenizers)
