mic_core_area(plugin_registry DEPS mic_base yaml-cpp nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})

# mic-manifest: writes a plugin library's manifest; mic_plugin() runs it after
# every link (in tree: this target; out of tree: mic::manifest, installed).
add_executable(mic-manifest manifest_tool/mic_manifest.cpp)
target_link_libraries(mic-manifest PRIVATE mic_plugin_registry)
target_compile_options(mic-manifest PRIVATE ${MIC_WARNINGS})
set_target_properties(mic-manifest PROPERTIES EXPORT_NAME manifest)
install(TARGETS mic-manifest EXPORT micTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
