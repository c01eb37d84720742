# Helpers shared by in-tree plugins (text normalisation, .npy reading, the
# codebook, demonstration pools, BPE). Built on interfaces/ only; plugins link
# it statically so each plugin stays one self-contained library.
file(GLOB support_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(mic_plugin_support STATIC ${support_sources})
target_include_directories(mic_plugin_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mic_plugin_support PUBLIC mic_interfaces nlohmann_json::nlohmann_json Eigen3::Eigen)
target_compile_options(mic_plugin_support PRIVATE ${MIC_WARNINGS})
set_target_properties(mic_plugin_support PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
