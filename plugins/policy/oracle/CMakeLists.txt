mic_plugin(oracle.cpp)
