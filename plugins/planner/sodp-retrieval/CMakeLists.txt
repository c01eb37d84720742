mic_plugin(sodp_retrieval.cpp LIBS mic::reverie mic::text)
