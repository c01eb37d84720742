mic_plugin(replay.cpp LIBS mic_plugin_support nlohmann_json::nlohmann_json)
