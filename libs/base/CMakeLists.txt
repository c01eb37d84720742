# Low-level helpers of the core and the plugins: file errors naming the file
# and the field, JSON and text reading, atomic writes, hashing.
mic_library(base DEPS mic_interfaces nlohmann_json::nlohmann_json)
