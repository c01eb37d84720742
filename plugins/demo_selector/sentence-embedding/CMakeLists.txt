mic_plugin(sentence_embedding.cpp TORCH LIBS mic_plugin_support)
