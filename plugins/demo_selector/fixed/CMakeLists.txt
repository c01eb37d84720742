mic_plugin(fixed.cpp LIBS mic::reverie)
