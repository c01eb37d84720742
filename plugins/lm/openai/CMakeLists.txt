mic_plugin(openai.cpp LIBS CURL::libcurl nlohmann_json::nlohmann_json)
