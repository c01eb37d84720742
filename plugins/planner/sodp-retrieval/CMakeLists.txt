mic_plugin(sodp_retrieval.cpp LIBS mic::text)
