mic_core_area(common DEPS nlohmann_json::nlohmann_json)
