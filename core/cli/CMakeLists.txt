# Subcommands register themselves (command.hpp), so they are compiled into
# the executable directly rather than through a static library.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(mic ${cli_sources})
target_include_directories(mic PRIVATE ${PROJECT_SOURCE_DIR}/core)
target_link_libraries(mic PRIVATE mic_core mic::features Boost::program_options)
target_compile_options(mic PRIVATE ${MIC_WARNINGS})
target_compile_definitions(mic PRIVATE ${MIC_CORE_DEFINITIONS})
# The installed `mic` finds its plugins relative to itself (see registry).
install(TARGETS mic RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
