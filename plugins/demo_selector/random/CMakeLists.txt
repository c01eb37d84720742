mic_plugin(random.cpp LIBS mic::reverie)
