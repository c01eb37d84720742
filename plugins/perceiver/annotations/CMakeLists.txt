mic_plugin(annotations.cpp LIBS mic::reverie mic::text)
