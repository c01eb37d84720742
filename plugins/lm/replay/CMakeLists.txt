mic_plugin(replay.cpp LIBS nlohmann_json::nlohmann_json)
