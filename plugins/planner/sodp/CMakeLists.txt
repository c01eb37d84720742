mic_plugin(sodp.cpp LIBS mic::text)
