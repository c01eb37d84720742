# Every folder plugins/<kind>/<name>/ with a CMakeLists.txt is a plugin; the
# global property MIC_IN_TREE_PLUGINS lists their targets (mic_<kind>_<name>),
# so tests that need every plugin built name none by hand.
file(GLOB plugin_lists CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*/CMakeLists.txt)
list(SORT plugin_lists)
set(in_tree_targets)
foreach(list_file ${plugin_lists})
  get_filename_component(dir ${list_file} DIRECTORY)
  add_subdirectory(${dir})
  get_filename_component(name ${dir} NAME)
  get_filename_component(kind_dir ${dir} DIRECTORY)
  get_filename_component(kind ${kind_dir} NAME)
  string(REPLACE "-" "_" target mic_${kind}_${name})
  if(TARGET ${target})
    list(APPEND in_tree_targets ${target})
  endif()
endforeach()
set_property(GLOBAL PROPERTY MIC_IN_TREE_PLUGINS ${in_tree_targets})
