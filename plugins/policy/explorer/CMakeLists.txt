mic_plugin(explorer.cpp LIBS mic::navigation mic::reverie)
