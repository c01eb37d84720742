# File formats of the published data and models: .npy, safetensors, Python literals.
mic_library(formats DEPS mic_base mic_text nlohmann_json::nlohmann_json Eigen3::Eigen)
