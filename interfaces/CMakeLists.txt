# The plugin contract: headers only. Plugins link this and nothing of core/.
add_library(mic_interfaces INTERFACE)
add_library(mic::interfaces ALIAS mic_interfaces)
target_include_directories(mic_interfaces INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Boost.DLL on std::filesystem, so plugins need no Boost library at link time.
target_compile_definitions(mic_interfaces INTERFACE BOOST_DLL_USE_STD_FS)
target_link_libraries(mic_interfaces INTERFACE Boost::headers ${CMAKE_DL_LIBS})
# The headers need C++17; out-of-tree plugins get it from the target.
target_compile_features(mic_interfaces INTERFACE cxx_std_17)
set_target_properties(mic_interfaces PROPERTIES EXPORT_NAME interfaces)
install(TARGETS mic_interfaces EXPORT micTargets)
install(DIRECTORY mic DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
