# The core: data, graph, environment, evaluation, plugin loading, runner.
# No libtorch here, so it builds and tests fast. Each area core/<area>/ is
# its own static library mic_<area> (declared in its CMakeLists.txt, with its
# dependencies), so an area and its tests build without the others.
# mic_core links them all. The CLI (core/cli/) links mic_core into `mic`.
set(MIC_CORE_DEFINITIONS
  MIC_VERSION="${PROJECT_VERSION}"
  MIC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  MIC_BUILD_PLUGIN_DIR="${MIC_PLUGIN_OUTPUT_DIR}"
  MIC_INSTALL_PLUGIN_DIR="${MIC_PLUGIN_INSTALL_DIR}")

# mic_core_area(<name> DEPS <libs...>): the area in the current folder.
function(mic_core_area name)
  cmake_parse_arguments(A "" "" "DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  add_library(mic_${name} STATIC ${sources})
  target_include_directories(mic_${name} PUBLIC ${PROJECT_SOURCE_DIR}/core)
  target_link_libraries(mic_${name} PUBLIC mic_interfaces ${A_DEPS})
  target_compile_options(mic_${name} PRIVATE ${MIC_WARNINGS})
  target_compile_definitions(mic_${name} PRIVATE ${MIC_CORE_DEFINITIONS})
  set_property(GLOBAL APPEND PROPERTY MIC_CORE_AREAS mic_${name})
endfunction()

file(GLOB area_lists CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
list(SORT area_lists)
foreach(list_file ${area_lists})
  get_filename_component(dir ${list_file} DIRECTORY)
  if(NOT dir MATCHES "/cli$")
    add_subdirectory(${dir})
  endif()
endforeach()
get_property(areas GLOBAL PROPERTY MIC_CORE_AREAS)
add_library(mic_core INTERFACE)
target_link_libraries(mic_core INTERFACE ${areas})

add_subdirectory(cli)
