mic_core_area(plugin_registry DEPS mic_base yaml-cpp nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
