mic_plugin(random.cpp)
