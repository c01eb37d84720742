mic_plugin(none.cpp)
