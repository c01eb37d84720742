mic_plugin(gosp.cpp LIBS mic::text)
