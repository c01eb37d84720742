mic_plugin(replay.cpp)
