mic_core_area(plugin_registry DEPS mic_common yaml-cpp ${CMAKE_DL_LIBS})
