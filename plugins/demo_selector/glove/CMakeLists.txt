mic_plugin(glove.cpp LIBS mic::reverie)
