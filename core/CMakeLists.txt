# mic_core: data, graph, environment, evaluation, plugin loading, runner.
# No libtorch here, so the core builds and tests fast. Each area keeps its
# own folder core/<area>/; the CLI (core/cli/) links it into `mic`.
file(GLOB core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
list(FILTER core_sources EXCLUDE REGEX "/cli/")
add_library(mic_core STATIC ${core_sources})
target_include_directories(mic_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mic_core PUBLIC mic_interfaces yaml-cpp nlohmann_json::nlohmann_json
                      SQLite::SQLite3 Threads::Threads ${CMAKE_DL_LIBS})
target_compile_options(mic_core PRIVATE ${MIC_WARNINGS})
target_compile_definitions(mic_core PRIVATE
  MIC_VERSION="${PROJECT_VERSION}"
  MIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MIC_BUILD_PLUGIN_DIR="${MIC_PLUGIN_OUTPUT_DIR}"
  MIC_INSTALL_PLUGIN_DIR="${MIC_PLUGIN_INSTALL_DIR}")

# Subcommands register themselves (core/cli/command.hpp), so they are linked
# into the executable directly rather than through a static library.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(mic ${cli_sources})
target_link_libraries(mic PRIVATE mic_core Boost::program_options)
target_compile_options(mic PRIVATE ${MIC_WARNINGS})
target_compile_definitions(mic PRIVATE MIC_VERSION="${PROJECT_VERSION}")
# The installed `mic` finds its plugins relative to itself.
set_target_properties(mic PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS mic RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
