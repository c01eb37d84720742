mic_plugin(hli.cpp)
