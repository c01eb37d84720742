find_package(GTest REQUIRED)
if(NOT MIC_WITH_TORCH)  # the suite tests every plugin, the libtorch ones included
  message(FATAL_ERROR "MIC_BUILD_TESTS=ON needs MIC_WITH_TORCH=ON (scripts/test.sh configures both)")
endif()
include(GoogleTest)

# mic_test(<name> <sources...> [LIBS <libs...>]): one GoogleTest executable,
# each TEST registered with ctest. Tests find the data in MIC_TEST_DATA
# (../shared/data beside the source checkout) and built plugins in
# MIC_TEST_PLUGIN_DIR. Every program links support/scratch_cache.cpp: caches
# of runs that give no --cache-dir go to the process's temporary scratch
# folder, not the build tree or the user's ~/.cache/mic.
set(MIC_TEST_DATA ${PROJECT_SOURCE_DIR}/../shared/data)
add_library(mic_test_scratch_cache OBJECT support/scratch_cache.cpp)
target_link_libraries(mic_test_scratch_cache PRIVATE GTest::gtest)
target_compile_options(mic_test_scratch_cache PRIVATE ${MIC_WARNINGS})
function(mic_test name)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS} $<TARGET_OBJECTS:mic_test_scratch_cache>)
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main mic_interfaces ${T_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_options(${name} PRIVATE ${MIC_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    MIC_TEST_DATA="${MIC_TEST_DATA}"
    MIC_TEST_PLUGIN_DIR="${MIC_PLUGIN_OUTPUT_DIR}"
    MIC_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MIC_TEST_BINARY_DIR="${CMAKE_BINARY_DIR}"
    MIC_TEST_CLI="$<TARGET_FILE:mic>")
  # GTEST_SKIP() (e.g. no CUDA device) is reported by ctest as skipped, never as passed.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "MIC_DATA=${MIC_TEST_DATA}"
                       SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endfunction()

# The suite mirrors the sources: tests/core/<area>/, tests/libs/<lib>/,
# tests/plugins/<kind>/[<name>/] (tests/support/ holds shared helpers). Every
# folder below tests/ with a CMakeLists.txt is added; a new folder needs no
# edit here.
file(GLOB_RECURSE test_lists CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
list(SORT test_lists)
foreach(list_file ${test_lists})
  get_filename_component(dir ${list_file} DIRECTORY)
  add_subdirectory(${dir})
endforeach()
