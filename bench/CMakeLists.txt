find_package(benchmark QUIET)
# Each benchmark keeps its own folder bench/<name>/ or a line here.
file(GLOB bench_lists CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
list(SORT bench_lists)
foreach(list_file ${bench_lists})
  get_filename_component(dir ${list_file} DIRECTORY)
  add_subdirectory(${dir})
endforeach()
