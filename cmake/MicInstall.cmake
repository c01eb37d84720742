# Installs what an out-of-tree plugin needs: the headers, the interface
# target, and mic_plugin() (find_package(mic) then mic_plugin(my.cpp)).
include(CMakePackageConfigHelpers)
install(EXPORT micTargets NAMESPACE mic:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mic)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/micConfig.cmake.in
  ${CMAKE_BINARY_DIR}/micConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mic)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/micConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/micConfig.cmake ${CMAKE_BINARY_DIR}/micConfigVersion.cmake
  ${PROJECT_SOURCE_DIR}/cmake/MicPlugin.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mic)
