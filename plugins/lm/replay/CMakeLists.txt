mic_plugin(replay.cpp LIBS mic::base nlohmann_json::nlohmann_json)
